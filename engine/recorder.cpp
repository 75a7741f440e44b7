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
  f.resize(n, p.spatial, true);
  for (std::size_t j = 0; j < n; ++j) {
    f.id[j] = std::uint32_t(j);
    copy_particle(p, world.index_of(std::uint32_t(j)), f, j, true);
  }
  return f;
}

void copy_particle(const Particles& p, std::size_t k, Frame& f, std::size_t j, bool forces) {
  f.x[j] = p.x[k], f.z[j] = p.z[k], f.vx[j] = p.vx[k], f.vz[j] = p.vz[k], f.w[j] = p.w[k];
  if (forces) f.fx[j] = p.fx[k], f.fz[j] = p.fz[k], f.t[j] = p.t[k];
  if (!p.spatial) return;
  f.y[j] = p.y[k], f.vy[j] = p.vy[k], f.wx[j] = p.wx[k], f.wz[j] = p.wz[k];
  if (forces) f.fy[j] = p.fy[k], f.tx[j] = p.tx[k], f.tz[j] = p.tz[k];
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

void CheckedWriter::release() {
  for (auto& r : held_) {
    if (auto* f = std::get_if<Frame>(&r)) {
      out_.write(*f);
      ++frames_;
    } else {
      out_.write(std::get<Event>(r));
    }
  }
  held_.clear();
  bytes_ = 0;
}

std::string RunChecks::check(const World& w) {
  const std::string what = balance_.check(w.energy(), w.external_work(), w.step_count());
  return what.empty() ? what : explain(what);
}

std::string RunChecks::explain(const std::string& what) const {
  const std::string advice = failure_advice(stability_, dt_);
  return advice.empty() ? what : what + "; " + advice;
}

} // namespace silo
