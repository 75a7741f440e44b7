// Velocity Verlet is second order: for an elastic, frictionless collision (e = 1, mu = 0) the
// kinetic-energy error of the whole collision, averaged over the phase at which contact
// begins within a step, must fall at least as dt^2.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "collide.hpp"

using namespace silo;

TEST_CASE("elastic collision energy error is second order in dt", "[collision][order]") {
  // v = 0.5 m/s head-on; dt = 1e-5 ... 6.25e-7 s (four halvings from the production step,
  // 17 to about 280 steps in contact);
  // 16 onset phases: gap = (3 + k/16) v dt. The order is the least-squares slope of
  // log(mean |dE|/E) against log(dt). A single phase is noisy (the error depends on where the
  // contact starts within a step), the phase average is not.
  std::vector<double> log_dt, log_err;
  for (int h = 0; h < 5; ++h) {
    const double dt = 1e-5 / std::pow(2.0, h);
    double sum = 0;
    const int phases = 16;
    for (int k = 0; k < phases; ++k) {
      const auto c =
          test::collide(test::collision_scene(false, 0.5, dt, 1.0, 0.0, 3.0 + k / double(phases)));
      REQUIRE(c.ended);
      sum += std::fabs(c.ke_after - c.ke_before) / c.ke_before;
    }
    log_dt.push_back(std::log(dt));
    log_err.push_back(std::log(sum / phases));
  }
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < log_dt.size(); ++i) mx += log_dt[i], my += log_err[i];
  mx /= log_dt.size(), my /= log_dt.size();
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < log_dt.size(); ++i)
    sxy += (log_dt[i] - mx) * (log_err[i] - my), sxx += (log_dt[i] - mx) * (log_dt[i] - mx);
  const double order = sxy / sxx;
  INFO("fitted order " << order << "; mean relative errors from dt = 1e-5: " << std::exp(log_err[0])
                       << " ... " << std::exp(log_err.back()));
  CHECK(order >= 2.0);
}
