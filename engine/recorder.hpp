#pragma once
#include <algorithm>
// Turns the world's state into trajectory frames (particles in stable-id order, so a frame
// does not depend on the memory order) and writes them.
#include "scene.hpp"
#include "trajectory.hpp"
#include "world.hpp"

namespace silo {

Frame capture(const World& world);

// The same for the particles whose memory index passes `keep` (a region of interest), into
// a frame whose storage is reused from call to call; forces only when asked for.
template <class Keep> void capture_if(const World& world, Keep keep, bool forces, Frame& f);

// How a scene's trajectory is stored (its quanta, or lossless).
Precision storage_precision(const Scene& scene, double diameter);

} // namespace silo

namespace silo {

template <class Keep> void capture_if(const World& world, Keep keep, bool forces, Frame& f) {
  const Particles& p = world.particles();
  f.step = world.step_count();
  f.time = world.time();
  f.id.clear();
  for (std::size_t k = 0; k < p.size(); ++k)
    if (keep(k)) f.id.push_back(p.id[k]);
  std::sort(f.id.begin(), f.id.end());
  const std::size_t n = f.id.size();
  for (auto* v : {&f.x, &f.z, &f.vx, &f.vz, &f.w}) v->resize(n);
  for (auto* v : {&f.fx, &f.fz, &f.t}) v->resize(forces ? n : 0);
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t k = world.index_of(f.id[j]);
    f.x[j] = p.x[k], f.z[j] = p.z[k], f.vx[j] = p.vx[k], f.vz[j] = p.vz[k], f.w[j] = p.w[k];
    if (forces) f.fx[j] = p.fx[k], f.fz[j] = p.fz[k], f.t[j] = p.t[k];
  }
}

} // namespace silo
