#include "integrate.hpp"

#include <cmath>

namespace silo {

namespace {
// S: the quasi-2D model's out-of-plane components too (gravity has no y component; the inertia
// of a sphere is isotropic, so every spin component is kicked alike).
template <bool S>
void kick_t(const ParticleState& p, const ParticleForces& f, Vec2 gravity, double dt) {
  const double dtf = 0.5 * dt;
  const double dtf_rotate = dtf / 0.4; // 1 / (2/5): sphere inertia
  const std::size_t n = p.x.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double m = p.mass[i];
    const double r = p.radius[i];
    // LIGGGHTS adds gravity to the force array (fix gravity: f += m g) after the contacts.
    const double fx = f.fx[i] + m * gravity.x;
    const double fz = f.fz[i] + m * gravity.z;
    const double dtfm = dtf / m;
    p.vx[i] += dtfm * fx;
    p.vz[i] += dtfm * fz;
    const double dti_rotate = dtf_rotate / (r * r * m);
    p.w[i] += dti_rotate * f.t[i];
    if constexpr (S) {
      p.vy[i] += dtfm * f.fy[i];
      p.wx[i] += dti_rotate * f.tx[i];
      p.wz[i] += dti_rotate * f.tz[i];
    }
  }
}
} // namespace

void kick(const ParticleState& p, const ParticleForces& f, Vec2 gravity, double dt) {
  if (p.spatial())
    kick_t<true>(p, f, gravity, dt);
  else
    kick_t<false>(p, f, gravity, dt);
}

void drift(const ParticleState& p, double dt) {
  const std::size_t n = p.x.size();
  if (p.spatial()) {
    for (std::size_t i = 0; i < n; ++i) {
      p.x[i] += dt * p.vx[i];
      p.y[i] += dt * p.vy[i];
      p.z[i] += dt * p.vz[i];
    }
    return;
  }
  for (std::size_t i = 0; i < n; ++i) {
    p.x[i] += dt * p.vx[i];
    p.z[i] += dt * p.vz[i];
  }
}

StateScan scan_state(const ParticleState& p, const Anchors& anchors) {
  StateScan out;
  const std::size_t n = p.x.size();
  const bool spatial = p.spatial(), test_moved = !anchors.x.empty();
  for (std::size_t i = 0; i < n; ++i) {
    out.bad = out.bad || !finite_state(p, i);
    if (test_moved) {
      const double dx = p.x[i] - anchors.x[i], dz = p.z[i] - anchors.z[i];
      const double dy = spatial ? p.y[i] - anchors.y[i] : 0.0;
      out.moved = out.moved || !(dx * dx + dz * dz + dy * dy <= anchors.limit);
    }
  }
  return out;
}

} // namespace silo
