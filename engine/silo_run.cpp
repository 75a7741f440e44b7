// silo_run: runs a scene (see docs/scene-format.md) and writes its trajectory.
#include <csignal>
#include <cstdio>
#include <exception>
#include <iostream>
#include <optional>

#include <CLI/CLI.hpp>

#include "run.hpp"
#include "trajectory.hpp"

namespace {

std::atomic<bool> stop_requested{false};
extern "C" void on_signal(int) {
  stop_requested.store(true);
}

// The embedded default until the silo protocol lands: a small box of 240 spheres (a
// triangular lattice with a small jitter) dropped onto its floor, settled for 0.3 s.
silo::Scene default_scene() {
  silo::Scene s;
  s.file = "(built-in default scene)";
  s.dt = 1e-5;
  s.steps = 30000;
  s.every_steps = 1000;
  const double d = 1e-3, width = 20e-3;
  std::uint64_t state = 12345;
  auto jitter = [&]() { // a fixed LCG: the same scene everywhere
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return (double(state >> 11) * 0x1.0p-53 - 0.5) * 0.1 * d;
  };
  for (int row = 0; row < 16; ++row)
    for (int col = 0; col < 15; ++col) {
      silo::ParticleSpec p;
      p.diameter = d;
      p.position = {(col + 1.0 + 0.5 * (row % 2)) * 1.2 * d + jitter(), (row + 1.0) * 1.2 * d};
      p.velocity = {0.0, -0.1};
      s.particles.push_back(p);
    }
  silo::Wall floor{silo::Wall::Kind::plane, {0, 0}, {0, 1}, {}, {}};
  silo::Wall left{silo::Wall::Kind::plane, {0, 0}, {1, 0}, {}, {}};
  silo::Wall right{silo::Wall::Kind::plane, {width, 0}, {-1, 0}, {}, {}};
  s.walls = {floor, left, right};
  return s;
}

} // namespace

int main(int argc, char** argv) {
  CLI::App app{"silo_run: a planar Hertz-Mindlin DEM engine (see README.md)"};
  std::string scene_file;
  std::optional<std::uint64_t> steps, every;
  std::optional<double> dt;
  std::optional<std::string> out;
  app.add_option("scene", scene_file, "scene file (TOML, docs/scene-format.md); none: built-in");
  app.add_option("--steps", steps, "number of steps (overrides time.steps)");
  app.add_option("--dt", dt, "time step in s (overrides time.dt)");
  app.add_option("--every", every, "record every N steps (overrides output.every_steps)");
  app.add_option("--out", out, "trajectory path (overrides output.trajectory)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? silo::exit_ok : silo::exit_invalid_input;
  }
  try {
    silo::Scene scene = scene_file.empty() ? default_scene() : silo::load_scene(scene_file);
    if (steps) scene.steps = *steps;
    if (dt) {
      if (!(*dt > 0.0)) throw silo::SceneError("--dt = " + std::to_string(*dt) + ": must be > 0");
      scene.dt = *dt;
    }
    if (every) {
      if (*every < 1) throw silo::SceneError("--every = 0: must be an integer >= 1");
      scene.every_steps = *every;
    }
    if (out) scene.trajectory = *out;
    silo::validate(scene);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    std::printf("silo_run: %s, model %s, %zu particles, %zu walls, dt = %g s, %llu steps\n",
                scene.file.c_str(), scene.model.c_str(), scene.particles.size(), scene.walls.size(),
                scene.dt, (unsigned long long)scene.steps);
    silo::RunHooks hooks;
    hooks.stop = &stop_requested;
    const auto r = silo::run_scene(scene, hooks);
    const double rate = r.wall_seconds > 0
                            ? double(r.steps) * double(scene.particles.size()) / r.wall_seconds
                            : 0.0;
    std::printf("silo_run: %llu steps, %llu frames -> %s (%.3g s, %.3g particle-steps/s)\n",
                (unsigned long long)r.steps, (unsigned long long)r.frames, scene.trajectory.c_str(),
                r.wall_seconds, rate);
    if (r.exit_code != silo::exit_ok)
      std::fprintf(stderr, "silo_run: %s; the trajectory holds the %llu frames before it\n",
                   r.message.c_str(), (unsigned long long)r.frames);
    else
      std::printf("next: silo_replay %s --export csv\n", scene.trajectory.c_str());
    return r.exit_code;
  } catch (const silo::SceneError& e) {
    std::fprintf(stderr, "silo_run: invalid input: %s\n", e.what());
    return silo::exit_invalid_input;
  } catch (const silo::TrajectoryError& e) {
    std::fprintf(stderr, "silo_run: %s\n", e.what());
    return silo::exit_invalid_input;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "silo_run: unexpected failure: %s\n", e.what());
    return silo::exit_unexpected;
  }
}
