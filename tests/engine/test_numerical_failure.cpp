// A numerical failure (here: a time step far too large for the impact, so the spheres pass
// deep into each other) stops the run with exit code 3 before the bad state is written;
// every frame written before it reads back.
#include <catch2/catch.hpp>

#include <filesystem>

#include "collide.hpp"
#include "scratch.hpp"
#include "trajectory.hpp"

using namespace silo;

TEST_CASE("an explosion is detected, reported and not written", "[failure]") {
  // 5 m/s head-on at dt = 1e-4 s: the spheres close 0.5 mm = R per step, so the first
  // contact already overlaps by 0.85 R, where the scene's derived limit (the elastic peak of
  // a 5 m/s impact) is 0.32 R. Such a step is refused at start-up; forced, the run-time
  // check stops it. (The checks at their boundaries: test_stability.cpp.)
  Scene s = test::collision_scene(false, 5.0, 1e-4, 0.3, 0.5, 0.15);
  s.max_overlap_ratio = 0.0; // derived ("auto"), as in a scene file that does not set it
  s.force_dt = true;
  s.steps = 50;
  s.trajectory = (silo::test::scratch() / "explosion.bin").string();
  const auto r = run_scene(s);
  CHECK(r.exit_code == exit_numerical_failure);
  CHECK(r.message.find("overlap") != std::string::npos);
  CHECK(r.steps == 1);
  TrajectoryReader in(s.trajectory);
  Frame f;
  std::uint64_t n = 0, last = 0;
  while (in.next(f)) {
    ++n, last = f.step;
    for (std::size_t k = 0; k < f.size(); ++k) CHECK(std::fabs(f.x[k]) > 0.5 * 0.5e-3);
  }
  CHECK(n == r.frames);
  CHECK(last + 1 == r.steps); // frame 0 only: the failed step 1 is not written

  // The same collision at dt = 1e-5 s is fine.
  s.dt = 1e-5;
  s.particles = test::collision_scene(false, 5.0, 1e-5, 0.3, 0.5).particles;
  CHECK(run_scene(s).exit_code == exit_ok);
}
