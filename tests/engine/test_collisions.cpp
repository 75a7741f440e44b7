// Head-on collisions against the LIGGGHTS 3.8 table of shared/contact-model.md, and the
// continuous limit against an independent integration of the contact ODE.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "collide.hpp"
#include "contact_ode.hpp"

using namespace silo;
using silo::test::contact_ode;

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
