#pragma once
// The Hertz-Mindlin contact law with tangential history, exactly as LIGGGHTS 3.8 evaluates
// `pair gran model hertz tangential history` (normal_model_hertz.h, tangential_model_history.h,
// surface_model_default.h); the formulas are in shared/contact-model.md and docs/contact-model.md.
//
// One evaluator serves pairs and walls (a wall is a particle of infinite mass and radius:
// the caller passes R* = R_i, m* = m_i and a zero partner spin) and, through the vector type
// V and the spin type S, the planar model (Vec2, double) and a 3-D model (Vec3, Vec3) alike.
// The operation order follows LIGGGHTS term by term so that the results agree to rounding.
#include <cmath>

#include "material.hpp"
#include "vec2.hpp"

namespace silo {

// sqrt(5/6) to the digits LIGGGHTS uses.
inline constexpr double sqrt_five_over_six =
    0.91287092917527685576161630466800355658790782499663875;

template <class V, class S> struct ContactResult {
  V force;      // total contact force on i (normal + tangential); on j it is -force
  S n_cross_ft; // n x F_t: torque on i is -c_i n x F_t, on j -c_j n x F_t
  double fn;    // signed normal force (negative = attractive end of a damped contact)
};

// d       = x_i - x_j (for a wall: x_i minus the contact point), r = |d|, rinv = 1/r
// delta   = R_i + R_j - r (overlap, > 0), r_star, m_star: effective radius and mass
// v_rel   = v_i - v_j, w_lever = c_i w_i + c_j w_j with the contact radii c = R - delta/2
// shear   = the contact's shear displacement, updated in place when update_shear is true
//           (it is false only for the start-up force evaluation, LIGGGHTS' setup pass).
template <class V, class S>
inline ContactResult<V, S> hertz_mindlin(const ContactLaw& law, double r_star, double m_star, V d,
                                         double rinv, double delta, V v_rel, S w_lever, V& shear,
                                         bool update_shear, double dt) {
  // Kinematics (surface_model_default.h): n from j to i, v_n < 0 while approaching,
  // slip velocity v_tr = v_t - (w_lever / r) x d  (= v_t - (c_i w_i + c_j w_j) x n).
  const V n = rinv * d;
  const double vn = dot(v_rel, n);
  const V vt = v_rel - vn * n;
  const S wr = rinv * w_lever;
  const V vtr = vt - cross(wr, d);

  // Normal force (normal_model_hertz.h): a = sqrt(R* delta),
  // k_n = 4/3 Y* a, S_n = 2 Y* a, k_t = S_t = 8 G* a, gamma = -2 sqrt(5/6) beta sqrt(S m*).
  const double a = std::sqrt(r_star * delta);
  const double sn = 2. * law.y_star * a;
  const double st = 8. * law.g_star * a;
  const double kn = 4. / 3. * law.y_star * a;
  const double kt = st;
  const double gamma_n = -2. * sqrt_five_over_six * law.beta * std::sqrt(sn * m_star);
  const double gamma_t =
      law.tangential_damping ? -2. * sqrt_five_over_six * law.beta * std::sqrt(st * m_star) : 0.0;
  double fn = -gamma_n * vn + kn * delta;
  if (law.limit_force && fn < 0.0) fn = 0.0;

  // Tangential force (tangential_model_history.h): accumulate, project onto the current
  // tangent plane without restoring the length, Coulomb test on the spring part only.
  if (update_shear) {
    shear = shear + dt * vtr;
    const double rsht = dot(shear, n);
    shear = shear - rsht * n;
  }
  const double shrmag = std::sqrt(dot(shear, shear));
  V ft = -kt * shear;
  const double ft_shear = kt * shrmag;
  const double ft_friction = law.mu * std::fabs(fn);
  if (ft_shear > ft_friction) {
    if (shrmag != 0.0) {
      const double ratio = ft_friction / ft_shear;
      ft = ratio * ft;
      shear = -ft / kt;
    } else {
      ft = V{};
    }
  } else {
    ft = ft - gamma_t * vtr;
  }
  return {fn * n + ft, cross(n, ft), fn};
}

} // namespace silo
