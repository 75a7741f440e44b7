// Head-on collisions against the LIGGGHTS 3.8 table of shared/contact-model.md, and the
// continuous limit against an independent integration of the contact ODE.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "collide.hpp"

using namespace silo;

namespace {

struct Row {
  bool wall;
  double dt, v, e_eff;
  int steps;
};

// shared/contact-model.md, "Discrete (LIGGGHTS 3.8.0, head-on ...)": e = 0.3, gap 3.3 v dt.
const Row table[] = {
    {false, 1e-6, 0.01, 0.29964, 382}, {false, 1e-6, 0.1, 0.29920, 241},
    {false, 1e-6, 0.5, 0.29883, 175},  {false, 1e-6, 1.0, 0.29857, 152},
    {false, 1e-5, 0.01, 0.29385, 38},  {false, 1e-5, 0.1, 0.29857, 23},
    {false, 1e-5, 0.5, 0.28699, 17},   {false, 1e-5, 1.0, 0.28735, 15},
    {true, 1e-6, 0.01, 0.29966, 439},  {true, 1e-6, 0.1, 0.29927, 277},
    {true, 1e-6, 0.5, 0.29890, 201},   {true, 1e-6, 1.0, 0.29883, 175},
    {true, 1e-5, 0.01, 0.29766, 43},   {true, 1e-5, 0.1, 0.29400, 27},
    {true, 1e-5, 0.5, 0.29761, 19},    {true, 1e-5, 1.0, 0.28699, 17},
};

// The contact ODE of shared/contact-model.md, m* xi'' = -(4/3) Y* sqrt(R*) xi^1.5
// - 2 sqrt(5/6) |beta| sqrt(2 Y* sqrt(R* xi) m*) xi', integrated with classical RK4 at a step
// of 1e-5 of the elastic Hertz time (written independently of the engine's kernels).
struct OdeResult {
  double e, contact_time, max_overlap;
};

OdeResult contact_ode(double e, double v, double r_star, double m_star, double y_star,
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

} // namespace

TEST_CASE("head-on collisions match the LIGGGHTS table", "[collision][liggghts]") {
  // e_eff within 5e-5 (the table prints 5 digits) and the exact number of steps in contact.
  for (const Row& r : table) {
    const auto c = test::collide(test::collision_scene(r.wall, r.v, r.dt, 0.3, 0.5));
    INFO((r.wall ? "wall" : "pair") << " dt " << r.dt << " v " << r.v << ": e_eff " << c.e_eff
                                    << ", steps " << c.steps_in_contact);
    CHECK(c.ended);
    CHECK(std::fabs(c.e_eff - r.e_eff) <= 5e-5);
    CHECK(c.steps_in_contact == r.steps);
  }
}

TEST_CASE("the contact ODE reproduces the reference ratios", "[collision][ode]") {
  // contact-model.md: for e = 0.3 the contact time is 1.19487 x the elastic Hertz time and
  // the maximum overlap 0.69116 x the elastic one; clamping F_n at 0 gives e = 0.39714. The
  // reference prints 5-6 digits: compare to 1e-4 relative.
  const double r_star = 0.25e-3, m_star = 0.5 * 1.3089969389957471e-6;
  const double y_star = mix(Material{}, Material{}).y_star;
  for (double v : {0.01, 1.0}) {
    const auto o = contact_ode(0.3, v, r_star, m_star, y_star);
    const double t_el = 2.868 * std::pow(m_star * m_star / (r_star * y_star * y_star * v), 0.2);
    const double xi_el = std::pow(15 * m_star * v * v / (16 * y_star * std::sqrt(r_star)), 0.4);
    CHECK(o.e == Approx(0.3).epsilon(1e-4));
    CHECK(o.contact_time / t_el == Approx(1.19487).epsilon(1e-4));
    CHECK(o.max_overlap / xi_el == Approx(0.69116).epsilon(1e-4));
    CHECK(contact_ode(0.3, v, r_star, m_star, y_star, true).e == Approx(0.39714).epsilon(1e-4));
  }
}

TEST_CASE("continuous limit: restitution, contact time and overlap at dt = 1e-7",
          "[collision][ode]") {
  // The engine's error is first order in dt (contact-model.md); at dt = 1e-7 s it is well
  // below the 0.3 % tolerance of the issue, which is what this test holds it to.
  const double r_star = 0.25e-3, m_star = 0.5 * 1.3089969389957471e-6;
  const double y_star = mix(Material{}, Material{}).y_star;
  for (double e : {0.1, 0.3, 0.7}) {
    for (double v : {0.01, 1.0}) {
      const auto c = test::collide(test::collision_scene(false, v, 1e-7, e, 0.5));
      const auto o = contact_ode(e, v, r_star, m_star, y_star);
      INFO("e " << e << " v " << v << ": e_eff " << c.e_eff << " (ode " << o.e << "), time "
                << c.steps_in_contact * 1e-7 << " (ode " << o.contact_time << "), overlap "
                << c.max_overlap << " (ode " << o.max_overlap << ")");
      CHECK(std::fabs(c.e_eff / e - 1) < 3e-3);
      CHECK(std::fabs(c.steps_in_contact * 1e-7 / o.contact_time - 1) < 3e-3);
      CHECK(std::fabs(c.max_overlap / o.max_overlap - 1) < 3e-3);
    }
  }
}
