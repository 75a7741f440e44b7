#pragma once
// Weighted nonlinear least squares by Levenberg-Marquardt (Eigen), with parameter standard
// errors from the covariance (J^T W J)^-1 and a warning when the problem is ill-conditioned.
#include <functional>
#include <string>
#include <vector>

namespace silo {

struct FitResult {
  std::vector<double> p, err;  // parameters and standard errors
  std::vector<double> err_cov; // the covariance's errors, never scaled by the scatter
  double chi2 = 0.0;
  int dof = 0;
  bool converged = false;
  bool scaled = false;    // errors multiplied by sqrt(chi2 / dof) (> 1: scatter beyond sigma)
  double condition = 0.0; // of the scaled normal matrix
  double max_correlation = 0.0;
  std::string warning; // empty, or why the result should not be trusted
};

using Model = std::function<double(double x, const std::vector<double>& p)>;

// Minimises sum ((y - f(x, p)) / sigma)^2 from p0 (sigma empty: unit weights, errors from the
// residual scatter). With stated sigmas the errors are the covariance's, scaled up by
// sqrt(chi2/dof) when that exceeds 1.
FitResult fit(const Model& f, const std::vector<double>& x, const std::vector<double>& y,
              const std::vector<double>& sigma, std::vector<double> p0);

// The fits of the reference study.
// phi(D) = a (1 + b exp(-D / c)); also Gamma*(D) and Gamma*(V_c).
double saturating(double x, const std::vector<double>& p);
// V_c = sqrt(gamma g D), D in m.
double exit_velocity(double d_m, const std::vector<double>& p);
// Beverloo: Q = C (D - k)^n with D, k in particle diameters (n fixed at 3/2 when p has two).
double beverloo(double d, const std::vector<double>& p);

} // namespace silo
