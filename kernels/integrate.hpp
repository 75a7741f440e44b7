#pragma once
// Kick-drift-kick velocity Verlet for spheres, as LIGGGHTS' fix nve/sphere (fix_nve_sphere.cpp):
//   v += dt/2 F/m ; w += dt/2 T/I ; x += dt v     with I = 2/5 m R^2 (sphere inertia).
// The factors are formed in LIGGGHTS' order (dtf / m, (dtf / 0.4) / (R R m)) so that the
// arithmetic matches it to the last bit.
#include <cmath>
#include <span>

#include "particle_view.hpp"

namespace silo {

// Half-step kick with the total force: contact force plus m g.
void kick(const ParticleState& p, const ParticleForces& f, Vec2 gravity, double dt);

// Full-step drift of the positions.
void drift(const ParticleState& p, double dt);

// The check a force evaluation starts with: whether a value of the state is not finite, and
// whether a particle lies farther than sqrt(limit) from its anchor (where the neighbour lists
// were built; NaN counts as far). Without anchors (x empty) only the first.
struct Anchors {
  std::span<const double> x, z, y = {}; // y: quasi-2D only
  double limit = 0.0;                   // squared distance (m^2)
  Anchors sub(std::size_t b, std::size_t e) const {
    auto part = [&](auto sp) { return sp.empty() ? sp : sp.subspan(b, e - b); };
    return {part(x), part(z), part(y), limit};
  }
};
struct StateScan {
  bool bad = false, moved = false;
};
inline void merge(StateScan& a, const StateScan& b) {
  a.bad = a.bad || b.bad, a.moved = a.moved || b.moved;
}
StateScan scan_state(const ParticleState& p, const Anchors& anchors);

// scan_state()'s test of one particle: every position, velocity and spin finite.
inline bool finite_state(const ParticleState& p, std::size_t i) {
  using std::isfinite;
  return isfinite(p.x[i]) && isfinite(p.z[i]) && isfinite(p.vx[i]) && isfinite(p.vz[i]) &&
         isfinite(p.w[i]) &&
         (!p.spatial() ||
          (isfinite(p.y[i]) && isfinite(p.vy[i]) && isfinite(p.wx[i]) && isfinite(p.wz[i])));
}

} // namespace silo
