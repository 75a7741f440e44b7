// Material constants against shared/contact-model.md (reference material: d = 1 mm,
// 2500 kg/m^3, Y = 5e6 Pa, nu = 0.45, e = 0.3). The document prints 7 significant digits, so
// the tolerance is half a unit of the 7th digit, relative (5e-7 / leading digit).
#include <catch2/catch.hpp>

#include <cmath>

#include "material.hpp"

using namespace silo;

TEST_CASE("material constants of the reference material", "[material]") {
  Material m; // defaults are the reference material
  const ContactLaw law = mix(m, m);
  CHECK(law.y_star == Approx(3.134796e6).epsilon(0.5e-6 / 3.13));
  CHECK(law.g_star == Approx(5.561735e5).epsilon(0.5e-6 / 5.56));
  CHECK(law.beta == Approx(-0.3578571).epsilon(0.5e-7 / 0.357));
  CHECK(sphere_mass(0.5e-3, m.density) == Approx(1.308997e-6).epsilon(0.5e-6 / 1.30));
  // The closed forms for one material: Y* = Y / (2 (1 - nu^2)), G* = Y / (4 (2 - nu)(1 + nu)).
  CHECK(law.y_star == Approx(5e6 / (2 * (1 - 0.45 * 0.45))).epsilon(1e-15));
  CHECK(law.g_star == Approx(5e6 / (4 * (2 - 0.45) * (1 + 0.45))).epsilon(1e-15));
  // e = 1: no damping at all.
  m.restitution = 1.0;
  CHECK(mix(m, m).beta == 0.0);
}
