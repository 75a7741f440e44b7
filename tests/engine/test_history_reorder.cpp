// The tangential history belongs to the pair, not to memory positions: rebuilding the
// neighbour structure and reordering the particles at random every step must give the same
// trajectory bytes as never reordering.
#include <catch2/catch.hpp>

#include <cstring>
#include <fstream>
#include <iterator>
#include <numeric>
#include <random>

#include "trajectory.hpp"

#include "run.hpp"
#include "scratch.hpp"

using namespace silo;

namespace {

// The test's files live in the process's scratch folder, not in the working directory.
std::string path(const std::string& name) {
  return (silo::test::scratch() / name).string();
}

// 64 polydisperse spheres dropped into a box: hundreds of lasting, sliding and rolling
// contacts with the walls and with each other.
Scene pile(const std::string& name) {
  Scene s;
  s.dt = 1e-5;
  s.steps = 4000;
  s.sort_every = 0;
  s.trajectory = path(name);
  std::mt19937_64 rng(7); // only to place the spheres; the run itself draws nothing
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int row = 0; row < 8; ++row)
    for (int col = 0; col < 8; ++col)
      s.particles.push_back({1e-3 * (1.0 + 0.1 * u(rng)),
                             {(col + 1.0) * 1.3e-3 + 0.1e-3 * u(rng), (row + 1.0) * 1.3e-3},
                             {0.1 * u(rng), -0.2},
                             50.0 * u(rng)});
  s.walls.push_back({Wall::Kind::plane, {0.0, 0.0}, {0.0, 1.0}, {}, {}});
  s.walls.push_back({Wall::Kind::plane, {0.0, 0.0}, {1.0, 0.0}, {}, {}});
  s.walls.push_back({Wall::Kind::plane, {11.7e-3, 0.0}, {-1.0, 0.0}, {}, {}});
  return s;
}

// Every frame equal, bit for bit, in both files.
bool same_frames(const std::string& a, const std::string& b) {
  TrajectoryReader ra(a), rb(b);
  Frame fa, fb;
  std::size_t n = 0;
  while (true) {
    const bool ga = ra.next(fa), gb = rb.next(fb);
    if (ga != gb) return false;
    if (!ga) return n > 1000;
    ++n;
    if (fa.step != fb.step || fa.id != fb.id) return false;
    for (auto [u, v] : {std::pair{&fa.x, &fb.x},
                        {&fa.z, &fb.z},
                        {&fa.vx, &fb.vx},
                        {&fa.vz, &fb.vz},
                        {&fa.w, &fb.w},
                        {&fa.fx, &fb.fx},
                        {&fa.fz, &fb.fz},
                        {&fa.t, &fb.t}})
      if (std::memcmp(u->data(), v->data(), 8 * u->size()) != 0) return false;
  }
}

} // namespace

TEST_CASE("history survives rebuilds and reordering", "[history][determinism]") {
  const auto plain = run_scene(pile("history_plain.bin"));
  REQUIRE(plain.exit_code == exit_ok);

  Scene shuffled = pile("history_shuffled.bin");
  shuffled.rebuild_every_step = true;
  std::mt19937_64 rng(11);
  std::uint64_t max_contacts = 0;
  RunHooks hooks;
  hooks.before_step = [&](World& w) {
    std::vector<std::uint32_t> order(w.particles().size());
    std::iota(order.begin(), order.end(), 0u);
    std::shuffle(order.begin(), order.end(), rng);
    w.permute(order);
    max_contacts = std::max(max_contacts, w.contacts());
  };
  const auto r = run_scene(shuffled, hooks);
  REQUIRE(r.exit_code == exit_ok);
  CHECK(max_contacts > 64); // the pile really has lasting contacts with history
  // The header holds the resolved scene, which says rebuild_every_step: compare the records.
  CHECK(same_frames(path("history_plain.bin"), path("history_shuffled.bin")));

  // And the history matters: forgetting it at every rebuild changes the trajectory.
  Scene forgetful = pile("history_forgetful.bin");
  forgetful.rebuild_every_step = true;
  RunHooks reset;
  reset.before_step = [&](World& w) { w.clear_shear_history(); };
  REQUIRE(run_scene(forgetful, reset).exit_code == exit_ok);
  CHECK_FALSE(same_frames(path("history_plain.bin"), path("history_forgetful.bin")));
}
