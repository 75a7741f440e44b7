#pragma once
// Head-on collisions run through the engine, as the LIGGGHTS decks of shared/liggghts set them
// up: first contact `gap_factor` steps after the start (gap = gap_factor v dt).
#include <cmath>

#include "run.hpp"

namespace silo::test {

struct Collision {
  double e_eff = 0.0;       // minus the ratio of the relative normal velocity after/before
  int steps_in_contact = 0; // steps after which the spheres overlap (LIGGGHTS' nonzero force)
  double max_overlap = 0.0; // m
  double ke_before = 0.0, ke_after = 0.0;
  bool ended = false;
  bool failed = false; // a step failed (an overlap beyond a radius): the collision stopped
};

inline Scene collision_scene(bool wall, double v, double dt, double e, double mu,
                             double gap_factor = 3.3) {
  Scene s;
  s.material.restitution = e;
  s.material.friction = mu;
  s.dt = dt;
  s.gravity = {0.0, 0.0};
  s.sort_every = 0;
  s.max_overlap_ratio = 1.0; // the integrator's own behaviour, not the run-time checks
  const double R = 0.5e-3, gap = gap_factor * v * dt;
  if (wall) {
    s.particles.push_back({1e-3, {R + gap, 0.0}, {-v, 0.0}, 0.0});
    s.walls.push_back({Wall::Kind::plane, {0.0, 0.0}, {1.0, 0.0}, {}, {}});
  } else {
    s.particles.push_back({1e-3, {-(R + 0.5 * gap), 0.0}, {0.5 * v, 0.0}, 0.0});
    s.particles.push_back({1e-3, {R + 0.5 * gap, 0.0}, {-0.5 * v, 0.0}, 0.0});
  }
  return s;
}

inline Collision collide(const Scene& s, long max_steps = 10000000) {
  World w = make_world(s);
  w.setup_forces();
  const auto& p = w.particles();
  const bool wall = p.size() == 1;
  auto rel_v = [&] { return wall ? p.vx[0] : p.vx[0] - p.vx[1]; };
  auto overlap = [&] {
    return wall ? p.radius[0] - p.x[0] : p.radius[0] + p.radius[1] - (p.x[1] - p.x[0]);
  };
  Collision c;
  const double v0 = rel_v();
  c.ke_before = w.kinetic_energy();
  bool touched = false;
  for (long k = 0; k < max_steps; ++k) {
    if (w.step().failed) {
      c.failed = true;
      break;
    }
    const double o = overlap();
    if (o > 0.0) {
      touched = true;
      ++c.steps_in_contact;
      c.max_overlap = std::fmax(c.max_overlap, o);
    } else if (touched) {
      c.ended = true;
      break;
    }
  }
  c.e_eff = -rel_v() / v0;
  c.ke_after = w.kinetic_energy();
  return c;
}

} // namespace silo::test
