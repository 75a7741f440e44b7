#pragma once
// Synthetic silo trajectories whose observables are known exactly, for the replay's tests.
#include <cmath>
#include <string>
#include <vector>

#include "analysis.hpp"
#include "trajectory.hpp"

namespace silo::test {

// A header for a W = 50 d silo with a D-wide outlet, d = 1 mm, consecutive frames `stride`
// steps apart (dt = 1e-5 s), lossless.
inline TrajectoryHeader silo_header(std::size_t particles, double outlet_d = 6,
                                    std::uint64_t stride = 1, double window_d = 0) {
  TrajectoryHeader h;
  h.particles = std::uint32_t(particles);
  h.dt = 1e-5;
  h.radius.assign(particles, 0.5e-3);
  h.recordings = {{"consecutive", false}, {"averages", true}};
  h.scene_toml = "[material]\ndensity = 2500\nfriction = 0.5\nrestitution = 0.3\n"
                 "[silo]\ndiameter = 0.001\nwidth_d = 50\nheight_d = 100\noutlet_d = " +
                 std::to_string(outlet_d) + "\nparticles = " + std::to_string(particles) +
                 "\n[protocol]\nseed = 1\n[record]\nstride_steps = " + std::to_string(stride) +
                 "\nwindow_d = " + std::to_string(window_d > 0 ? window_d : outlet_d) +
                 "\nroi_margin_d = 2\n";
  return h;
}

// The same header for the quasi-2D model (format version 4): spheres between front and back
// walls depth_d diameters apart (the replay reads depth_d; it does not check y against it).
inline TrajectoryHeader quasi2d(TrajectoryHeader h, double depth_d = 1.1) {
  h.model = "quasi2d";
  h.version = 4;
  h.scene_toml = "model = \"quasi2d\"\ndepth_d = " + std::to_string(depth_d) + "\n" + h.scene_toml;
  return h;
}

// n particles (ids 0..n-1) at rest at the origin, in the consecutive recording (no forces);
// spatial: with the quasi-2D model's y components too.
inline Frame empty_frame(std::size_t n, std::uint64_t step, double dt, bool spatial = false) {
  Frame f;
  f.recording = 0;
  f.step = step;
  f.time = double(step) * dt;
  f.id.resize(n);
  for (std::size_t k = 0; k < n; ++k) f.id[k] = std::uint32_t(k);
  f.resize(n, spatial, false); // every quantity 0
  return f;
}

// Writes the frames (and events) to a file and analyses it as silo_replay does.
inline std::string write_trajectory(const std::string& path, const TrajectoryHeader& h,
                                    const std::vector<Frame>& frames,
                                    const std::vector<Event>& events = {}) {
  TrajectoryWriter w(path, h);
  std::size_t e = 0;
  for (const auto& f : frames) {
    while (e < events.size() && events[e].step <= f.step) w.write(events[e++]);
    w.write(f);
  }
  while (e < events.size()) w.write(events[e++]);
  w.close();
  return path;
}

inline Results analyse_file(const std::string& path, const AnalysisOptions& opt = {}) {
  TrajectoryReader in(path);
  const std::string why = analysis_precheck(in, opt);
  if (!why.empty()) throw ReplayError(why);
  Analysis a(in.header(), opt);
  Frame f;
  Event ev;
  int kind;
  while ((kind = in.next(f, ev)) != 0) {
    if (kind == 1)
      a.add(f);
    else
      a.add(ev);
  }
  return a.finish();
}

} // namespace silo::test
