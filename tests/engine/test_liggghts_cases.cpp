// Step-by-step agreement with LIGGGHTS 3.8 on the committed cases of tests/reference/cases
// (oblique and sliding contacts, unequal diameters, spin, several simultaneous contacts under
// gravity, plane walls): every particle, every step, to 1e-8 relative, where "relative" is
// taken against the largest value the quantity takes in the case (shared/contact-model.md):
// positions against the smallest radius, velocities against the largest speed, spins against
// that speed over the smallest radius, forces and torques against their largest magnitude.
// 1e-8 leaves room for rounding differences (summation order, 17-digit text) amplified over a
// few thousand steps, and none for a different algorithm: any deviation of the model (a
// clamp, a rescaled shear, R instead of R - delta/2) shows at 1e-3 or more.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "support.hpp"

using namespace silo;

namespace {

void compare_case(const std::string& name) {
  const std::string base = test::reference_dir() + "/cases/" + name;
  Scene s = load_scene(base + ".toml");
  const auto ref = test::read_table(base + ".dat");
  const std::size_t n = s.particles.size();
  REQUIRE(ref.size() == (s.steps + 1) * n);
  const auto frames = test::simulate(s);
  REQUIRE(frames.size() == s.steps + 1);

  double rmin = INFINITY, vmax = 0, fmax = 0, tmax = 0;
  for (auto& p : s.particles) rmin = std::min(rmin, 0.5 * p.diameter);
  for (auto& row : ref) {
    const double m = row[10];
    vmax = std::max(vmax, std::hypot(row[4], row[5]));
    fmax = std::max(fmax, std::hypot(row[7] - m * s.gravity.x, row[8] - m * s.gravity.z));
    tmax = std::max(tmax, std::fabs(row[9]));
  }
  double worst[6] = {0, 0, 0, 0, 0, 0};
  for (std::size_t k = 0; k < ref.size(); ++k) {
    const auto& row = ref[k];
    const std::size_t step = std::size_t(row[0]), id = std::size_t(row[1]) - 1;
    const Frame& f = frames[step];
    REQUIRE(f.step == step);
    REQUIRE(f.id[id] == id);
    const double m = row[10];
    // LIGGGHTS dumps the total force; the trajectory holds the contact force.
    const double fx = row[7] - m * s.gravity.x, fz = row[8] - m * s.gravity.z;
    const double e[6] = {std::max(std::fabs(f.x[id] - row[2]), std::fabs(f.z[id] - row[3])) / rmin,
                         std::max(std::fabs(f.vx[id] - row[4]), std::fabs(f.vz[id] - row[5])) /
                             vmax,
                         std::fabs(f.w[id] - row[6]) / (vmax / rmin),
                         std::max(std::fabs(f.fx[id] - fx), std::fabs(f.fz[id] - fz)) / fmax,
                         std::fabs(f.t[id] - row[9]) / (tmax > 0 ? tmax : 1.0),
                         0.0};
    for (int q = 0; q < 5; ++q) worst[q] = std::max(worst[q], e[q]);
  }
  INFO(name << ": worst relative deviation: position " << worst[0] << ", velocity " << worst[1]
            << ", spin " << worst[2] << ", force " << worst[3] << ", torque " << worst[4]);
  for (int q = 0; q < 5; ++q) CHECK(worst[q] < 1e-8);
  // The test must see real contact: forces and torques of the case are not all zero.
  CHECK(fmax > 0.0);
}

} // namespace

TEST_CASE("LIGGGHTS step by step: oblique spinning pair", "[liggghts]") {
  compare_case("oblique_pair");
}
TEST_CASE("LIGGGHTS step by step: unequal spinning spheres", "[liggghts]") {
  compare_case("unequal_spin");
}
TEST_CASE("LIGGGHTS step by step: sliding on a plane wall", "[liggghts]") {
  compare_case("wall_slide_spin");
}
TEST_CASE("LIGGGHTS step by step: polydisperse pile under gravity", "[liggghts]") {
  compare_case("pile_gravity");
}
TEST_CASE("LIGGGHTS step by step: default LIGGGHTS keeps separated shear until a rebuild",
          "[liggghts]") {
  compare_case("pile_gravity_liggghts_default");
}

TEST_CASE("the two history rules really differ on the pile", "[liggghts]") {
  // Without the emulation the default-LIGGGHTS pile is not reproduced: the test above is not
  // passing by accident.
  Scene s = load_scene(test::reference_dir() + "/cases/pile_gravity_liggghts_default.toml");
  const auto keep = test::simulate(s);
  s.keep_shear_until_rebuild = false;
  const auto forget = test::simulate(s);
  double dev = 0;
  for (std::size_t k = 0; k < s.particles.size(); ++k)
    dev = std::max(dev, std::fabs(keep.back().x[k] - forget.back().x[k]));
  CHECK(dev > 1e-6);
}
