// Are the fits' standard errors right? For each fit of the reference study, data drawn from
// known parameters with known Gaussian errors, fitted again for many seeds: the scatter of the
// estimates against the mean stated error, the pulls (estimate - truth) / error, and how
// often the truth lies within 3 stated errors (99.73 % if the errors are right).
//
//   fit_calibration [SEEDS]        (docs/replay.md has the output of 2000 seeds)
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "fit.hpp"
#include "rng.hpp"

using namespace silo;

namespace {
double gaussian(Rng& rng) {
  const double u = 1.0 - rng.uniform(), v = rng.uniform();
  return std::sqrt(-2.0 * std::log(u)) * std::cos(2 * std::numbers::pi * v);
}
} // namespace

int main(int argc, char** argv) {
  const int seeds = argc > 1 ? std::stoi(argv[1]) : 2000;
  const std::vector<double> D = {3, 4, 5, 6, 8, 10, 12, 15, 20, 25};
  std::vector<double> Dm;
  for (double v : D) Dm.push_back(v * 1e-3);
  struct Case {
    const char* name;
    Model f;
    const std::vector<double>& x;
    std::vector<double> truth, p0;
    double noise; // relative
  };
  const std::vector<Case> cases = {
      {"phi(D) = a (1 + b exp(-D/c))", saturating, D, {0.82, -0.25, 4.0}, {0.8, -0.1, 2.0}, 0.002},
      {"Gamma*(D) = a (1 + b exp(-D/c))", saturating, D, {700, 0.8, 5.0}, {600, 0.5, 3.0}, 0.01},
      {"V_c = sqrt(gamma g D)", exit_velocity, Dm, {1.1}, {1.0}, 0.02},
      {"Q = C (D - k)^(3/2)", beverloo, D, {120, 1.6}, {100, 1.0}, 0.02},
      {"Q = C (D - k)^n", beverloo, D, {120, 1.6, 1.5}, {100, 1.0, 1.4}, 0.005},
  };
  std::printf(
      "%d seeds per fit; errors from the covariance (J^T W J)^-1 with the stated sigmas\n\n",
      seeds);
  std::printf(
      "| fit | parameter | truth | mean estimate | scatter (sd) | mean stated error | "
      "scatter / error | pull sd | within 3 errors |\n|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& c : cases) {
    const std::size_t m = c.truth.size();
    std::vector<double> sum(m), sum2(m), err(m), pull2(m), within(m);
    int ok = 0;
    Rng rng(12345);
    for (int s = 0; s < seeds; ++s) {
      std::vector<double> y, sig;
      for (double v : c.x) {
        const double mv = c.f(v, c.truth);
        sig.push_back(c.noise * std::fabs(mv));
        y.push_back(mv + sig.back() * gaussian(rng));
      }
      const FitResult r = fit(c.f, c.x, y, sig, c.p0);
      if (!r.converged || !std::isfinite(r.err_cov[0])) continue;
      ++ok;
      for (std::size_t k = 0; k < m; ++k) {
        sum[k] += r.p[k], sum2[k] += r.p[k] * r.p[k], err[k] += r.err_cov[k];
        const double pull = (r.p[k] - c.truth[k]) / r.err_cov[k];
        pull2[k] += pull * pull;
        within[k] += std::fabs(pull) < 3 ? 1 : 0;
      }
    }
    for (std::size_t k = 0; k < m; ++k) {
      const double mean = sum[k] / ok, sd = std::sqrt(sum2[k] / ok - mean * mean);
      const double e = err[k] / ok;
      std::printf("| %s | p%zu | %g | %.5g | %.4g | %.4g | %.3f | %.3f | %.2f %% |\n", c.name, k,
                  c.truth[k], mean, sd, e, sd / e, std::sqrt(pull2[k] / ok), 100 * within[k] / ok);
    }
    if (ok < seeds)
      std::printf("| %s | %d of %d fits failed | | | | | | | |\n", c.name, seeds - ok, seeds);
  }
  return 0;
}
