#pragma once
// The Hertz-Mindlin contact law with tangential history, exactly as LIGGGHTS 3.8 evaluates
// `pair gran model hertz tangential history` (normal_model_hertz.h, tangential_model_history.h,
// surface_model_default.h); the formulas are in shared/contact-model.md and docs/contact-model.md.
//
// One evaluator serves pairs and walls (a wall is a particle of infinite mass and radius:
// the caller passes R* = R_i, m* = m_i and a zero partner spin) and, through the vector type
// V, the spin type S and the real type R, the planar model (Vec2, double, double), a 3-D
// model (Vec3, Vec3, double) and SIMD batches of contacts (kernels/simd.hpp: R a batch of
// doubles, V and S built from it) alike. The operation order follows LIGGGHTS term by term
// so that the results agree to rounding; the two branches of the Coulomb test are both
// evaluated and one is selected (where()), so a batch computes each lane exactly as the
// scalar code does.
#include <cmath>

#include "material.hpp"
#include "vec2.hpp"

namespace silo {

// sqrt(5/6) to the digits LIGGGHTS uses.
inline constexpr double sqrt_five_over_six =
    0.91287092917527685576161630466800355658790782499663875;

// The scalar selection; kernels/simd.hpp adds the batch ones.
inline double where(bool c, double a, double b) {
  return c ? a : b;
}
inline Vec2 where(bool c, Vec2 a, Vec2 b) {
  return c ? a : b;
}
// Whether any contact of c holds (kernels/simd.hpp adds the batch one).
inline bool any_lane(bool c) {
  return c;
}

template <class V, class S, class R = double> struct ContactResult {
  V force;      // total contact force on i (normal + tangential); on j it is -force
  S n_cross_ft; // n x F_t: torque on i is -c_i n x F_t, on j -c_j n x F_t
  R fn;         // signed normal force (negative = attractive end of a damped contact)
};

// d       = x_i - x_j (for a wall: x_i minus the contact point), r = |d|, rinv = 1/r
// delta   = R_i + R_j - r (overlap, > 0), r_star, m_star: effective radius and mass
// v_rel   = v_i - v_j, w_lever = c_i w_i + c_j w_j with the contact radii c = R - delta/2
// shear   = the contact's shear displacement, updated in place when update_shear is true
//           (it is false only for the start-up force evaluation, LIGGGHTS' setup pass).
template <class V, class S, class R = double>
[[gnu::always_inline]] inline ContactResult<V, S, R>
hertz_mindlin(const ContactLaw& law, R r_star, R m_star, V d, R rinv, R delta, V v_rel, S w_lever,
              V& shear, bool update_shear, double dt) {
  using std::fabs, std::sqrt; // and xsimd's, found by argument-dependent lookup
  // Kinematics (surface_model_default.h): n from j to i, v_n < 0 while approaching,
  // slip velocity v_tr = v_t - (w_lever / r) x d  (= v_t - (c_i w_i + c_j w_j) x n).
  const V n = rinv * d;
  const R vn = dot(v_rel, n);
  const V vt = v_rel - vn * n;
  const S wr = rinv * w_lever;
  const V vtr = vt - cross(wr, d);

  // Normal force (normal_model_hertz.h): a = sqrt(R* delta),
  // k_n = 4/3 Y* a, S_n = 2 Y* a, k_t = S_t = 8 G* a, gamma = -2 sqrt(5/6) beta sqrt(S m*).
  const R a = sqrt(r_star * delta);
  const R sn = 2. * law.y_star * a;
  const R st = 8. * law.g_star * a;
  const R kn = 4. / 3. * law.y_star * a;
  const R kt = st;
  const R gamma_n = -2. * sqrt_five_over_six * law.beta * sqrt(sn * m_star);
  const R gamma_t =
      law.tangential_damping ? R(-2. * sqrt_five_over_six * law.beta * sqrt(st * m_star)) : R(0.0);
  R fn = -gamma_n * vn + kn * delta;
  if (law.limit_force) fn = where(fn < 0.0, R(0.0), fn);

  // Tangential force (tangential_model_history.h): accumulate, project onto the current
  // tangent plane without restoring the length, Coulomb test on the spring part only.
  if (update_shear) {
    shear = shear + dt * vtr;
    const R rsht = dot(shear, n);
    shear = shear - rsht * n;
  }
  const R shrmag = sqrt(dot(shear, shear));
  const V ft0 = -kt * shear;
  const R ft_shear = kt * shrmag;
  const R ft_friction = law.mu * fabs(fn);
  // Sliding (ft_shear > ft_friction): the spring scaled back to the Coulomb limit and the
  // shear with it (a zero spring stays zero); sticking: the spring plus tangential damping.
  const auto slide = ft_shear > ft_friction;
  const V ft_stick = ft0 - gamma_t * vtr;
  // Where no contact slides (on a batch: no lane), the sliding branch, which would select
  // nothing, is left out: its divisions (one, and one per component of the shear), which the
  // core's divider takes one batch at a time (docs/speed.md, "A ceiling"). The same results.
  if (!any_lane(slide)) return {fn * n + ft_stick, cross(n, ft_stick), fn};
  const auto spring = shrmag != 0.0;
  const R ratio = ft_friction / ft_shear;
  const V ft_slide = where(spring, ratio * ft0, V{});
  const V ft = where(slide, ft_slide, ft_stick);
  shear = where(slide && spring, -ft_slide / kt, shear);
  return {fn * n + ft, cross(n, ft), fn};
}

// The energy a contact stores (J): the normal Hertz spring, the integral of k_n delta over the
// overlap, (2/5) k_n delta^2 = (8/15) Y* sqrt(R*) delta^(5/2), and the tangential spring at
// its present stiffness, k_t |s|^2 / 2. (k_t follows the overlap, so the tangential part is
// the spring's energy at this state, not the work done on it: the model is not exactly
// conservative, which the energy balance's margin covers.)
inline double contact_elastic_energy(const ContactLaw& law, double r_star, double delta,
                                     double shear_sq) {
  const double a = std::sqrt(r_star * delta);
  return 0.4 * (4. / 3. * law.y_star * a) * delta * delta + 0.5 * (8. * law.g_star * a) * shear_sq;
}

} // namespace silo
