// Tangential mechanics against rigid-body theory: an oblique impact that ends rolling, and a
// sphere on an inclined plane in the rolling and the slipping regime.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "run.hpp"

using namespace silo;

namespace {

Scene one_sphere_on_floor(double mu, double dt, Vec2 gravity) {
  Scene s;
  s.material.friction = mu;
  s.dt = dt;
  s.gravity = gravity;
  s.sort_every = 0;
  s.walls.push_back({Wall::Kind::plane, {0.0, 0.0}, {0.0, 1.0}, {}, {}});
  return s;
}

} // namespace

TEST_CASE("an oblique impact on a wall ends rolling", "[rolling]") {
  // 45 degrees, 0.5 m/s, mu = 0.5, dt = 1e-6. With enough friction (mu > 2/7 v_t / ((1+e) v_n))
  // the contact point sticks before the sphere leaves, and a sphere that leaves rolling keeps
  // v_t' = 5/7 v_t (angular momentum about the contact point is conserved) and
  // w = v_t' / R. The tangential spring leaves a small residual oscillation; 0.5 % bounds it.
  const double R = 0.5e-3, v = 0.5, vt = v * std::cos(std::numbers::pi / 4);
  Scene s = one_sphere_on_floor(0.5, 1e-6, {0.0, 0.0});
  s.particles.push_back({2 * R, {0.0, R + 1e-6}, {vt, -vt}, 0.0});
  World w = make_world(s);
  w.setup_forces();
  bool touched = false;
  for (int k = 0; k < 100000; ++k) {
    w.step();
    if (w.contacts() > 0)
      touched = true;
    else if (touched)
      break;
  }
  REQUIRE(touched);
  const auto& p = w.particles();
  INFO("v_t'/v_t = " << p.vx[0] / vt << ", w R / v_t = " << p.w[0] * R / vt);
  CHECK(p.vz[0] > 0.0);
  CHECK(std::fabs(p.vx[0] / vt / (5.0 / 7.0) - 1) < 5e-3);
  // Rolling on a floor with normal +z: v_x = w R (w about +y).
  CHECK(std::fabs(p.w[0] * R / vt / (5.0 / 7.0) - 1) < 5e-3);
}

TEST_CASE("a sphere on an incline rolls below tan = 3.5 mu and slips above", "[rolling]") {
  // Rigid-body theory: rolling without slipping needs a friction force 2/7 m g sin(theta)
  // <= mu m g cos(theta), i.e. tan(theta) <= 3.5 mu; then a = 5/7 g sin(theta). Above it the
  // sphere slides: a = g (sin - mu cos), and the spin grows at 5/2 mu g cos / R.
  // The plane is the floor z = 0 and gravity is tilted. The sphere starts at its static
  // Hertz overlap; accelerations are least-squares slopes over 20-60 ms, after the start-up
  // transient of the normal and tangential springs has decayed. Tolerance 0.5 %.
  const double R = 0.5e-3, g = 9.81, mu = 0.5, dt = 1e-5;
  const double y_star = mix(Material{}, Material{}).y_star;
  for (double theta_deg : {20.0, 45.0, 58.0, 62.0, 75.0}) {
    const double th = theta_deg * std::numbers::pi / 180;
    const double m = sphere_mass(R, 2500.0);
    const double delta =
        std::pow(m * g * std::cos(th) / (4.0 / 3.0 * y_star * std::sqrt(R)), 2.0 / 3.0);
    Scene s = one_sphere_on_floor(mu, dt, {g * std::sin(th), -g * std::cos(th)});
    s.particles.push_back({2 * R, {0.0, R - delta}, {0.0, 0.0}, 0.0});
    s.initial_overlap_max = 0.05;
    World w = make_world(s);
    w.setup_forces();
    double st = 0, sv = 0, sw = 0, stt = 0, stv = 0, stw = 0;
    int n = 0;
    for (int k = 1; k <= 6000; ++k) {
      w.step();
      const double t = k * dt;
      if (t < 0.02) continue;
      const auto& p = w.particles();
      st += t, sv += p.vx[0], sw += p.w[0], stt += t * t, stv += t * p.vx[0], stw += t * p.w[0];
      ++n;
    }
    const double den = n * stt - st * st;
    const double a = (n * stv - st * sv) / den, alpha = (n * stw - st * sw) / den;
    const bool rolls = std::tan(th) < 3.5 * mu;
    const double a_ref =
        rolls ? 5.0 / 7.0 * g * std::sin(th) : g * (std::sin(th) - mu * std::cos(th));
    const double alpha_ref = rolls ? a_ref / R : 2.5 * mu * g * std::cos(th) / R;
    INFO("theta " << theta_deg << (rolls ? " rolls" : " slips") << ": a = " << a << " (theory "
                  << a_ref << "), dw/dt = " << alpha << " (theory " << alpha_ref << ")");
    CHECK(std::fabs(a / a_ref - 1) < 5e-3);
    CHECK(std::fabs(alpha / alpha_ref - 1) < 5e-3);
  }
}
