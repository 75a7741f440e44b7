// Step-by-step agreement with LIGGGHTS 3.8 on the committed cases of tests/reference/cases
// (oblique and sliding contacts, unequal diameters, spin, several simultaneous contacts under
// gravity, plane walls): every particle, every step, to 1e-8 relative, where "relative" is
// taken against the largest value the quantity takes in the case (shared/contact-model.md):
// positions against the smallest radius, velocities against the largest speed, spins against
// that speed over the smallest radius, forces and torques against their largest magnitude.
// 1e-8 leaves room for rounding differences (summation order, 17-digit text) amplified over a
// few thousand steps, and none for a different algorithm: any deviation of the model (a
// clamp, a rescaled shear, R instead of R - delta/2) shows at 1e-3 or more.
//
// The q3d_* cases are the quasi-2D model's (model = "quasi2d"): 3-D centres, velocities, spins,
// forces and torques, between the front (y = -depth/2) and back (y = +depth/2) plane walls,
// compared component by component with the same normalisations (magnitudes of 3-vectors).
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

// The quasi-2D cases. Table columns: step id x y z vx vy vz omegax omegay omegaz fx fy fz tqx
// tqy tqz mass (make_references.py); the frame's w and t are the y components, wx, wz and
// tx, tz the others.
void compare_case_3d(const std::string& name) {
  const std::string base = test::reference_dir() + "/cases/" + name;
  Scene s = load_scene(base + ".toml");
  REQUIRE(s.model == "quasi2d");
  const auto ref = test::read_table(base + ".dat");
  const std::size_t n = s.particles.size();
  REQUIRE(ref.size() == (s.steps + 1) * n);
  const auto frames = test::simulate(s);
  REQUIRE(frames.size() == s.steps + 1);
  for (const Frame& f : frames) { // the model's frames carry every component
    REQUIRE(f.size() == n);
    REQUIRE((f.y.size() == n && f.vy.size() == n && f.wx.size() == n && f.wz.size() == n));
    REQUIRE((f.fy.size() == n && f.tx.size() == n && f.tz.size() == n));
  }

  auto norm = [](double a, double b, double c) { return std::sqrt(a * a + b * b + c * c); };
  // Gravity lies in the x-z plane: fy holds none.
  const double gx = s.gravity.x, gz = s.gravity.z;
  double rmin = INFINITY, vmax = 0, fmax = 0, tmax = 0;
  double fy_max = 0, tx_max = 0, tz_max = 0;
  for (auto& p : s.particles) rmin = std::min(rmin, 0.5 * p.diameter);
  for (auto& row : ref) {
    REQUIRE(row.size() == 18);
    const double m = row[17];
    vmax = std::max(vmax, norm(row[5], row[6], row[7]));
    fmax = std::max(fmax, norm(row[11] - m * gx, row[12], row[13] - m * gz));
    tmax = std::max(tmax, norm(row[14], row[15], row[16]));
    fy_max = std::max(fy_max, std::fabs(row[12]));
    tx_max = std::max(tx_max, std::fabs(row[14]));
    tz_max = std::max(tz_max, std::fabs(row[16]));
  }
  auto dev3 = [](double a0, double b0, double a1, double b1, double a2, double b2) {
    return std::max({std::fabs(a0 - b0), std::fabs(a1 - b1), std::fabs(a2 - b2)});
  };
  double worst[5] = {0, 0, 0, 0, 0};
  for (std::size_t k = 0; k < ref.size(); ++k) {
    const auto& row = ref[k];
    const std::size_t step = std::size_t(row[0]), id = std::size_t(row[1]) - 1;
    const Frame& f = frames[step];
    REQUIRE(f.step == step);
    REQUIRE(f.id[id] == id);
    const double m = row[17];
    // LIGGGHTS dumps the total force; the trajectory holds the contact force.
    const double fx = row[11] - m * gx, fy = row[12], fz = row[13] - m * gz;
    const double e[5] = {dev3(f.x[id], row[2], f.y[id], row[3], f.z[id], row[4]) / rmin,
                         dev3(f.vx[id], row[5], f.vy[id], row[6], f.vz[id], row[7]) / vmax,
                         dev3(f.wx[id], row[8], f.w[id], row[9], f.wz[id], row[10]) / (vmax / rmin),
                         dev3(f.fx[id], fx, f.fy[id], fy, f.fz[id], fz) / fmax,
                         dev3(f.tx[id], row[14], f.t[id], row[15], f.tz[id], row[16]) /
                             (tmax > 0 ? tmax : 1.0)};
    for (int q = 0; q < 5; ++q) worst[q] = std::max(worst[q], e[q]);
  }
  INFO(name << ": worst relative deviation: position " << worst[0] << ", velocity " << worst[1]
            << ", spin " << worst[2] << ", force " << worst[3] << ", torque " << worst[4]);
  for (int q = 0; q < 5; ++q) CHECK(worst[q] < 1e-8);
  // The test must see real 3-D contact: forces and torques are not all zero, nor confined to
  // the planar model's components.
  CHECK(fmax > 0.0);
  CHECK(fy_max > 0.0);
  CHECK(tx_max > 0.0);
  CHECK(tz_max > 0.0);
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

TEST_CASE("LIGGGHTS step by step, quasi-2D: oblique pair, line of centres out of the x-z plane",
          "[liggghts]") {
  compare_case_3d("q3d_pair_out_of_plane");
}
TEST_CASE("LIGGGHTS step by step, quasi-2D: a sphere hits the front wall, then the back wall",
          "[liggghts]") {
  compare_case_3d("q3d_face_hits");
}
TEST_CASE("LIGGGHTS step by step, quasi-2D: spin about an in-plane axis drives a sphere along y "
          "into a face",
          "[liggghts]") {
  compare_case_3d("q3d_inplane_axis_spin");
}
TEST_CASE("LIGGGHTS step by step, quasi-2D: polydisperse pile between the faces", "[liggghts]") {
  compare_case_3d("q3d_pile");
}
