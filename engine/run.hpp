#pragma once
// Running an explicit scene: build the world, start up, step, record, stop on failure.
#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "scene.hpp"
#include "world.hpp"

namespace silo {

// The exit codes of both tools (README, "Exit codes").
enum ExitCode : int {
  exit_ok = 0,
  exit_unexpected = 1,
  exit_invalid_input = 2,
  exit_numerical_failure = 3,
  exit_interrupted = 4,
};

// The world of an explicit scene; its overlap limit is the scene's, or derived from the
// scene's fastest impact (engine/stability.hpp) when the scene leaves it to "auto". adjust, if
// given, sees the configuration last (a benchmark's settings that a scene does not name).
World make_world(const Scene& scene, const std::function<void(WorldConfig&)>& adjust = {});

struct RunResult {
  int exit_code = exit_ok;
  std::string message;      // what went wrong, for the user
  std::uint64_t steps = 0;  // steps completed
  std::uint64_t frames = 0; // frames written
  double wall_seconds = 0.0;
  // The steps' part of it (run_scene(): from the first step to the end, the start-up before it
  // left out: the world built, the first forces, the first frame; what LIGGGHTS' loop time is).
  double step_seconds = 0.0;
  std::string report;        // a short human summary (silo runs)
  double energy_worst = 0.0; // largest energy rise seen, in units of the balance's allowance
};

struct RunHooks {
  // Called before every step (tests use it to reorder or rebuild at will).
  std::function<void(World&)> before_step;
  // Set asynchronously (a signal) to stop after the current step.
  const std::atomic<bool>* stop = nullptr;
};

// Runs the scene and writes its trajectory to scene.trajectory. Frames already written stay
// readable whatever happens later in the run; on a numerical failure the trajectory ends at
// the last frame that passed every check. Throws SceneError when the time step is refused.
RunResult run_scene(const Scene& scene, const RunHooks& hooks = {});

} // namespace silo
