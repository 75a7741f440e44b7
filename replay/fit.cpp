#include "fit.hpp"

#include <cmath>

#include <Eigen/Dense>

namespace silo {

double saturating(double x, const std::vector<double>& p) {
  return p[0] * (1.0 + p[1] * std::exp(-x / p[2]));
}
double exit_velocity(double d_m, const std::vector<double>& p) {
  return std::sqrt(std::max(0.0, p[0] * 9.81 * d_m));
}
double beverloo(double d, const std::vector<double>& p) {
  const double n = p.size() > 2 ? p[2] : 1.5;
  return d > p[1] ? p[0] * std::pow(d - p[1], n) : 0.0;
}

FitResult fit(const Model& f, const std::vector<double>& x, const std::vector<double>& y,
              const std::vector<double>& sigma, std::vector<double> p0) {
  using Eigen::MatrixXd, Eigen::VectorXd;
  const int n = int(x.size()), m = int(p0.size());
  FitResult r;
  r.dof = n - m;
  auto resid = [&](const std::vector<double>& p, VectorXd& res) {
    res.resize(n);
    for (int i = 0; i < n; ++i) res[i] = (y[i] - f(x[i], p)) / (sigma.empty() ? 1.0 : sigma[i]);
    return res.squaredNorm();
  };
  auto jacobian = [&](const std::vector<double>& p, MatrixXd& J) {
    J.resize(n, m);
    VectorXd r0, r1;
    resid(p, r0);
    for (int k = 0; k < m; ++k) {
      std::vector<double> q = p;
      const double h = 1e-7 * std::max(std::fabs(p[k]), 1e-8);
      q[k] += h;
      resid(q, r1);
      J.col(k) = -(r1 - r0) / h; // d(model/sigma)/dp
    }
  };
  std::vector<double> p = p0;
  VectorXd res;
  double chi2 = resid(p, res);
  double lambda = 1e-3;
  MatrixXd J;
  for (int it = 0; it < 500; ++it) {
    jacobian(p, J);
    const MatrixXd A = J.transpose() * J;
    const VectorXd g = J.transpose() * res;
    bool improved = false;
    while (lambda < 1e12) {
      MatrixXd Ad = A;
      for (int k = 0; k < m; ++k) Ad(k, k) += lambda * std::max(A(k, k), 1e-300);
      const VectorXd step = Ad.ldlt().solve(g);
      std::vector<double> q = p;
      for (int k = 0; k < m; ++k) q[k] += step[k];
      VectorXd rq;
      const double c = resid(q, rq);
      if (std::isfinite(c) && c < chi2) {
        const double drop = chi2 - c;
        p = q, res = rq, chi2 = c;
        lambda = std::max(lambda / 10, 1e-12);
        improved = true;
        if (drop <= 1e-12 * (chi2 + 1e-300)) r.converged = true;
        break;
      }
      lambda *= 10;
    }
    if (!improved) {
      r.converged = true; // no step lowers chi2: a minimum (to the Jacobian's accuracy)
      break;
    }
    if (r.converged) break;
  }
  r.p = p;
  r.chi2 = chi2;
  jacobian(p, J);
  const MatrixXd A = J.transpose() * J;
  // Conditioning of the normal matrix scaled to unit diagonal (parameter units drop out).
  VectorXd dscale = A.diagonal().cwiseSqrt();
  r.err.assign(m, NAN);
  r.err_cov.assign(m, NAN);
  if ((dscale.array() > 0).all()) {
    const MatrixXd As = dscale.asDiagonal().inverse() * A * dscale.asDiagonal().inverse();
    Eigen::SelfAdjointEigenSolver<MatrixXd> es(As);
    const double lo = es.eigenvalues().minCoeff(), hi = es.eigenvalues().maxCoeff();
    r.condition = lo > 0 ? hi / lo : INFINITY;
    if (lo > 0) {
      MatrixXd C = A.inverse();
      double s2 = 1.0;
      if (sigma.empty())
        s2 = r.dof > 0 ? chi2 / r.dof : NAN;
      else if (r.dof > 0 && chi2 / r.dof > 1.0)
        s2 = chi2 / r.dof, r.scaled = true;
      for (int k = 0; k < m; ++k) r.err[k] = std::sqrt(C(k, k) * s2);
      r.err_cov.resize(m);
      for (int k = 0; k < m; ++k) r.err_cov[k] = std::sqrt(C(k, k) * (sigma.empty() ? s2 : 1.0));
      for (int a = 0; a < m; ++a)
        for (int b = a + 1; b < m; ++b)
          r.max_correlation =
              std::max(r.max_correlation, std::fabs(C(a, b)) / std::sqrt(C(a, a) * C(b, b)));
    }
  }
  if (r.dof < 0)
    r.warning = "more parameters than points";
  else if (!r.converged)
    r.warning = "did not converge";
  else if (!(r.condition < 1e10))
    r.warning = "ill-conditioned (condition number " + std::to_string(r.condition) +
                "): the data do not determine every parameter";
  else if (r.max_correlation > 0.999)
    r.warning = "parameters correlated at " + std::to_string(r.max_correlation) +
                ": the data determine a combination, not each";
  else if (r.dof == 0)
    r.warning = "as many parameters as points: no error estimate from the scatter";
  return r;
}

} // namespace silo
