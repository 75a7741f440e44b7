#pragma once
// Kick-drift-kick velocity Verlet for spheres, as LIGGGHTS' fix nve/sphere (fix_nve_sphere.cpp):
//   v += dt/2 F/m ; w += dt/2 T/I ; x += dt v     with I = 2/5 m R^2 (sphere inertia).
// The factors are formed in LIGGGHTS' order (dtf / m, (dtf / 0.4) / (R R m)) so that the
// arithmetic matches it to the last bit.
#include <span>

#include "particle_view.hpp"

namespace silo {

// Half-step kick with the total force: contact force plus m g.
void kick(const ParticleState& p, const ParticleForces& f, Vec2 gravity, double dt);

// Full-step drift of the positions.
void drift(const ParticleState& p, double dt);

} // namespace silo
