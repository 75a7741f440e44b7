// run_scene() times its steps apart from its start-up (RunResult::step_seconds), as LIGGGHTS'
// loop time leaves out its set-up: perf/liggghts_compare.py divides by the steps' time.
#include <catch2/catch.hpp>

#include <chrono>
#include <thread>

#include "collide.hpp"
#include "scratch.hpp"

using namespace silo;

TEST_CASE("run_scene times its steps apart from its start-up", "[run]") {
  Scene s = test::collision_scene(false, 1.0, 1e-5, 0.3, 0.5);
  s.steps = 20;
  s.trajectory = (silo::test::scratch() / "timed.bin").string();
  RunHooks hooks;
  int calls = 0;
  // 30 ms spent before the first step: within the steps' time, as any step's work is.
  hooks.before_step = [&](World&) {
    if (calls++ == 0) std::this_thread::sleep_for(std::chrono::milliseconds(30));
  };
  const auto r = run_scene(s, hooks);
  REQUIRE(r.exit_code == exit_ok);
  CHECK(calls == 20);
  CHECK(r.step_seconds >= 0.030);
  // The start-up (the world built, the first forces and frame) is not in it.
  CHECK(r.step_seconds < r.wall_seconds);
}
