// A vertical column of spheres on a floor under gravity comes to rest, and every overlap is the
// Hertz overlap of the weight above that contact: F = 4/3 Y* sqrt(R*) delta^1.5 (at rest the
// damping term vanishes and there is no tangential force in a vertical column).
#include <catch2/catch.hpp>

#include <cmath>

#include "run.hpp"

using namespace silo;

TEST_CASE("a column of spheres settles to the Hertz overlaps", "[column]") {
  const int n = 10;
  const double d = 1e-3, R = 0.5 * d, g = 9.81;
  Scene s;
  s.dt = 1e-5;
  s.gravity = {0.0, -g};
  s.sort_every = 0;
  s.walls.push_back({Wall::Kind::plane, {0.0, 0.0}, {0.0, 1.0}, {}, {}});
  for (int k = 0; k < n; ++k)
    s.particles.push_back({d, {0.0, R + k * (d + 1e-6) + 1e-6}, {0.0, 0.0}, 0.0});
  World w = make_world(s);
  w.setup_forces();
  const double m = w.particles().mass[0];
  // Rest: Ek / (N m g d) <= 1e-6, reached well within 0.5 s (the damping time of the
  // slowest column mode at e = 0.3 is a few ms).
  double ek = 0;
  int k = 0;
  for (; k < 50000; ++k) {
    w.step();
    ek = w.kinetic_energy();
    if (k > 1000 && ek / (n * m * g * d) <= 1e-6) break;
  }
  INFO("Ek / (N m g d) = " << ek / (n * m * g * d) << " after " << k << " steps");
  REQUIRE(ek / (n * m * g * d) <= 1e-6);
  // Keep going a little so the residual oscillation is far below the tolerance, then compare.
  for (int j = 0; j < 20000; ++j) w.step();
  const auto& p = w.particles();
  const double y_star = w.config().pair_law.y_star;
  auto hertz = [&](double force, double r_star) {
    return std::pow(force / (4.0 / 3.0 * y_star * std::sqrt(r_star)), 2.0 / 3.0);
  };
  // The tolerance 1e-3 is on the overlap, relative; the residual motion contributes ~1e-6.
  const double floor_overlap = R - p.z[0];
  CHECK(std::fabs(floor_overlap / hertz(n * m * g, R) - 1) < 1e-3);
  for (int c = 0; c + 1 < n; ++c) {
    const double overlap = d - (p.z[c + 1] - p.z[c]);
    INFO("contact " << c << ": overlap " << overlap << ", Hertz "
                    << hertz((n - 1 - c) * m * g, R / 2));
    CHECK(std::fabs(overlap / hertz((n - 1 - c) * m * g, 0.5 * R) - 1) < 1e-3);
    CHECK(p.x[c] == 0.0);
  }
}
