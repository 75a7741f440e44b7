// World::kinetic_energy_above(limit, some), the clog detector's test, decides kinetic_energy()
// > limit (or NaN) exactly, whichever particles it is given first and wherever its sum over
// them may stop: against the full sum on the same states, mid-step (the last kick owed) and
// settled.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "run.hpp"

using namespace silo;

TEST_CASE("kinetic_energy_above decides the full sum against the limit", "[energy]") {
  const double d = 1e-3;
  Scene s;
  s.dt = 1e-5;
  s.gravity = {0.0, -9.81};
  s.sort_every = 0;
  s.walls.push_back({Wall::Kind::plane, {0.0, 0.0}, {0.0, 1.0}, {}, {}});
  // A row of spheres resting on the floor, apart from each other, and a few moving.
  const int n = 40;
  for (int k = 0; k < n; ++k) {
    const double v = k % 10 == 3 ? 0.1 * (1 + k) : 0.0;
    s.particles.push_back({d, {2.0 * d * k, 0.5 * d}, {v, 0.0}, 0.0});
  }
  World w = make_world(s);
  w.setup_forces();
  w.step(); // the last kick owed: the energies are those of the completed step
  const double e = w.kinetic_energy();
  REQUIRE(e > 0.0);
  const std::vector<std::uint32_t> slow{0, 1, 2}, fast{3, 0, 13}, all_fast{13, 23, 33, 3};
  std::vector<std::uint32_t> everyone;
  for (std::uint32_t i = 0; i < std::uint32_t(n); ++i) everyone.push_back(i);
  for (const double limit : {0.0, 0.25 * e, 0.999 * e, e, 1.001 * e, 4.0 * e, -1.0}) {
    INFO("limit " << limit / e << " of the energy");
    const bool above = e > limit;
    CHECK(w.kinetic_energy_above(limit, {}) == above);
    CHECK(w.kinetic_energy_above(limit, slow) == above);
    CHECK(w.kinetic_energy_above(limit, fast) == above);
    CHECK(w.kinetic_energy_above(limit, all_fast) == above);
    CHECK(w.kinetic_energy_above(limit, everyone) == above);
  }
  CHECK(w.kinetic_energy() == e); // reading left the state as it was
  // A non-finite velocity anywhere is above any limit, listed or not.
  w.place(7, {2.0 * d * 7, 0.0, 0.5 * d}, {std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0}, {});
  CHECK(w.kinetic_energy_above(4.0 * e, slow));
  CHECK(w.kinetic_energy_above(4.0 * e, std::vector<std::uint32_t>{7}));
}
