#include "integrate.hpp"

namespace silo {

void kick(const ParticleState& p, const ParticleForces& f, Vec2 gravity, double dt) {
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
  }
  if (!p.spatial()) return;
  // The quasi-2D model's out-of-plane components (gravity has no y component; the inertia of
  // a sphere is isotropic, so every spin component is kicked alike).
  for (std::size_t i = 0; i < n; ++i) {
    const double m = p.mass[i];
    const double r = p.radius[i];
    const double dtfm = dtf / m;
    p.vy[i] += dtfm * f.fy[i];
    const double dti_rotate = dtf_rotate / (r * r * m);
    p.wx[i] += dti_rotate * f.tx[i];
    p.wz[i] += dti_rotate * f.tz[i];
  }
}

void drift(const ParticleState& p, double dt) {
  const std::size_t n = p.x.size();
  for (std::size_t i = 0; i < n; ++i) {
    p.x[i] += dt * p.vx[i];
    p.z[i] += dt * p.vz[i];
  }
  if (!p.spatial()) return;
  for (std::size_t i = 0; i < n; ++i) p.y[i] += dt * p.vy[i];
}

} // namespace silo
