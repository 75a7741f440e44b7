#include "recorder.hpp"

#include <algorithm>
#include <numeric>

namespace silo {

Frame capture(const World& world) {
  // Stable-id order without sorting: the ids present are 0 .. n-1 (scenes number them so,
  // and the silo inserts in id order), and the world maps each to its memory index.
  const Particles& p = world.particles();
  Frame f;
  f.step = world.step_count();
  f.time = world.time();
  const std::size_t n = p.size();
  f.id.resize(n);
  for (auto* v : {&f.x, &f.z, &f.vx, &f.vz, &f.w, &f.fx, &f.fz, &f.t}) v->resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t k = world.index_of(std::uint32_t(j));
    f.id[j] = std::uint32_t(j);
    f.x[j] = p.x[k], f.z[j] = p.z[k], f.vx[j] = p.vx[k], f.vz[j] = p.vz[k], f.w[j] = p.w[k];
    f.fx[j] = p.fx[k], f.fz[j] = p.fz[k], f.t[j] = p.t[k];
  }
  return f;
}

Precision storage_precision(const Scene& s, double diameter) {
  Precision q;
  if (s.lossless()) return q;
  q.position = s.quantum_position_d * diameter;
  q.velocity = s.quantum_velocity;
  q.omega = s.quantum_omega;
  q.force = s.quantum_force;
  q.torque = s.quantum_torque;
  return q;
}

} // namespace silo
