#pragma once
// The contact ODE of a head-on collision, integrated independently of the engine's kernels:
// the reference for the collision tests and for perf/stability_scan.
#include <cmath>
#include <numbers>

namespace silo::test {

// The contact ODE of shared/contact-model.md, m* xi'' = -(4/3) Y* sqrt(R*) xi^1.5
// - 2 sqrt(5/6) |beta| sqrt(2 Y* sqrt(R* xi) m*) xi', integrated with classical RK4 at a step
// of 1e-5 of the elastic Hertz time (written independently of the engine's kernels).
struct OdeResult {
  double e, contact_time, max_overlap;
};

inline OdeResult contact_ode(double e, double v, double r_star, double m_star, double y_star,
                             bool clamp = false) {
  const double log_e = std::log(e);
  const double beta =
      std::fabs(log_e) / std::sqrt(log_e * log_e + std::numbers::pi * std::numbers::pi);
  auto acc = [&](double xi, double u) {
    const double a = std::sqrt(r_star * std::fmax(xi, 0.0));
    double f = 4.0 / 3.0 * y_star * a * xi +
               2.0 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(2.0 * y_star * a * m_star) * u;
    if (clamp && f < 0) f = 0;
    return -f / m_star;
  };
  const double t_hertz = 2.868 * std::pow(m_star * m_star / (r_star * y_star * y_star * v), 0.2);
  const double h = 1e-5 * t_hertz;
  double xi = 0.0, u = v, t = 0.0, xi_max = 0.0;
  while (true) {
    const double k1x = u, k1u = acc(xi, u);
    const double k2x = u + 0.5 * h * k1u, k2u = acc(xi + 0.5 * h * k1x, u + 0.5 * h * k1u);
    const double k3x = u + 0.5 * h * k2u, k3u = acc(xi + 0.5 * h * k2x, u + 0.5 * h * k2u);
    const double k4x = u + h * k3u, k4u = acc(xi + h * k3x, u + h * k3u);
    const double xn = xi + h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double un = u + h / 6.0 * (k1u + 2 * k2u + 2 * k3u + k4u);
    if (xn <= 0.0 && t > 0.0) {
      // Interpolate the exit linearly within the last step.
      const double frac = xi / (xi - xn);
      return {-(u + frac * (un - u)) / v, t + frac * h, xi_max};
    }
    xi = xn, u = un, t += h;
    xi_max = std::fmax(xi_max, xi);
  }
}

} // namespace silo::test
