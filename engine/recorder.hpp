#pragma once
// Turns the world's state into trajectory frames (particles in stable-id order, so a frame
// does not depend on the memory order) and writes them once the run's checks pass.
#include <algorithm>
#include <variant>

#include "scene.hpp"
#include "trajectory.hpp"
#include "world.hpp"

namespace silo {

Frame capture(const World& world);
// Particle k (memory index) into slot j of a frame sized for it (Frame::resize).
void copy_particle(const Particles& p, std::size_t k, Frame& f, std::size_t j, bool forces);

// The same for the particles whose memory index passes `keep` (a region of interest), into
// a frame whose storage is reused from call to call; forces only when asked for.
template <class Keep> void capture_if(const World& world, Keep keep, bool forces, Frame& f);

// How a scene's trajectory is stored (its quanta, or lossless).
Precision storage_precision(const Scene& scene, double diameter);

// Records wait here until the run's next check passes (release); a failure drops them, so
// that the trajectory ends at the last state that passed every check. full(): the records
// held take more than 64 MB, and the run should check (and release) now.
class CheckedWriter {
public:
  explicit CheckedWriter(TrajectoryWriter& out) : out_(out) {}
  void write(const Frame& f) {
    held_.emplace_back(f);
    bytes_ += f.size() * (sizeof(std::uint32_t) + 8 * sizeof(double));
  }
  void write(const Event& e) {
    held_.emplace_back(e);
    bytes_ += e.ids.size() * sizeof(std::uint32_t);
  }
  void release();
  void drop() { held_.clear(), bytes_ = 0; }
  bool full() const { return bytes_ > (std::size_t(64) << 20); }
  std::uint64_t frames() const { return frames_; } // frames released so far
  TrajectoryWriter& out() { return out_; }

private:
  TrajectoryWriter& out_;
  std::vector<std::variant<Frame, Event>> held_;
  std::size_t bytes_ = 0;
  std::uint64_t frames_ = 0;
};

// The run-time checks beyond those of every step (non-finite state, overlaps): the energy
// balance every checks.energy_every_steps steps, with the failure message's advice.
class RunChecks {
public:
  RunChecks(const Scene& scene, const Stability& stability)
      : balance_(scene.energy_margin), every_(scene.energy_every_steps), dt_(scene.dt),
        stability_(stability) {}
  void start(const World& w) { balance_.reset(w.energy(), w.external_work(), w.step_count()); }
  bool due(const World& w) const { return w.step_count() % every_ == 0; }
  // The energy balance now: empty, or the failure with its advice.
  std::string check(const World& w);
  // A step's failure with the advice appended.
  std::string explain(const std::string& what) const;
  void set_stability(const Stability& s) { stability_ = s; }
  const Stability& stability() const { return stability_; }
  double worst() const { return balance_.worst(); }

private:
  EnergyBalance balance_;
  std::uint64_t every_;
  double dt_;
  Stability stability_;
};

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
  f.resize(n, p.spatial, forces);
  for (std::size_t j = 0; j < n; ++j) copy_particle(p, world.index_of(f.id[j]), f, j, forces);
}

} // namespace silo
