#pragma once
#include <algorithm>
// Turns the world's state into trajectory frames (particles in stable-id order, so a frame
// does not depend on the memory order) and writes them.
#include "scene.hpp"
#include "trajectory.hpp"
#include "world.hpp"

namespace silo {

Frame capture(const World& world);

// The same for the particles whose memory index passes `keep` (a region of interest).
template <class Keep> Frame capture_if(const World& world, Keep keep);

// How a scene's trajectory is stored (its quanta, or lossless).
Precision storage_precision(const Scene& scene, double diameter);

} // namespace silo

namespace silo {

template <class Keep> Frame capture_if(const World& world, Keep keep) {
  const Particles& p = world.particles();
  Frame f;
  f.step = world.step_count();
  f.time = world.time();
  for (std::size_t k = 0; k < p.size(); ++k)
    if (keep(k)) f.id.push_back(p.id[k]);
  std::sort(f.id.begin(), f.id.end());
  for (auto id : f.id) {
    const std::size_t k = world.index_of(id);
    f.x.push_back(p.x[k]), f.z.push_back(p.z[k]);
    f.vx.push_back(p.vx[k]), f.vz.push_back(p.vz[k]), f.w.push_back(p.w[k]);
    f.fx.push_back(p.fx[k]), f.fz.push_back(p.fz[k]), f.t.push_back(p.t[k]);
  }
  return f;
}

} // namespace silo
