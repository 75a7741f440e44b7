#include "stability.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "scene.hpp"

namespace silo {

// Hertz's head-on impact (elastic, undamped): with k = 4/3 Y* sqrt(R*), the peak overlap is
// (15 m* v^2 / (16 Y* sqrt(R*)))^(2/5) and the contact time 2.94324 (peak overlap) / v
// (Johnson, Contact Mechanics, 11.2). Damping shortens the peak (0.69 of it at e = 0.3) and
// lengthens the contact (1.19 of it): both elastic values are bounds on the damped ones.
double hertz_peak_overlap(const ContactLaw& law, double r_star, double m_star, double v) {
  return std::pow(15.0 * m_star * v * v / (16.0 * law.y_star * std::sqrt(r_star)), 0.4);
}

double hertz_time(const ContactLaw& law, double r_star, double m_star, double v) {
  return 2.9432412 * hertz_peak_overlap(law, r_star, m_star, v) / v;
}

double static_overlap(const ContactLaw& law, double r_star, double force) {
  return std::pow(3.0 * force / (4.0 * law.y_star * std::sqrt(r_star)), 2.0 / 3.0);
}

double rayleigh_time(const Material& m, double radius) {
  const double g = m.youngs_modulus / (2.0 * (1.0 + m.poisson_ratio));
  return std::numbers::pi * radius * std::sqrt(m.density / g) / (0.1631 * m.poisson_ratio + 0.8766);
}

namespace {
struct Sizes {
  double r_min = 0.0, r_max = 0.0;
  double total_mass = 0.0;
};
Sizes sizes(const Scene& s) {
  Sizes z;
  if (s.is_silo) {
    const double p = s.silo.polydispersity, r = 0.5 * s.silo.diameter;
    z.r_min = r * (1 - p), z.r_max = r * (1 + p);
    z.total_mass = s.silo.particles * sphere_mass(z.r_max, s.material.density);
  } else {
    z.r_min = INFINITY;
    for (const auto& ps : s.particles) {
      const double r = 0.5 * ps.diameter;
      z.r_min = std::min(z.r_min, r), z.r_max = std::max(z.r_max, r);
      z.total_mass += sphere_mass(r, s.material.density);
    }
  }
  return z;
}
} // namespace

double fastest_speed(const Scene& s, double top) {
  const double g = std::sqrt(s.gravity.x * s.gravity.x + s.gravity.z * s.gravity.z);
  if (s.is_silo) {
    const auto& q = s.silo;
    const double vx = std::fabs(q.insert_velocity.x) + q.insert_noise;
    const double vz = std::fabs(q.insert_velocity.z) + q.insert_noise;
    const double vy = s.quasi2d() ? q.insert_noise : 0.0; // the quasi-2D model's vy noise
    const double h = std::max(top, q.height_d * q.diameter);
    return std::sqrt(vx * vx + vy * vy + vz * vz + 2.0 * g * h);
  }
  // The speed a particle would have with all its kinetic energy, spin included (a spinning
  // sphere can roll off at up to its surface speed), in translation: |v|^2 + (2/5) R^2 |w|^2.
  double v0 = 0.0;
  for (const auto& ps : s.particles) {
    const Vec3 v = ps.velocity3(), w = ps.omega3();
    const double r = 0.5 * ps.diameter;
    v0 = std::max(v0, std::sqrt(dot(v, v) + 0.4 * r * r * dot(w, w)));
  }
  return v0 + g * double(s.steps) * s.dt;
}

Stability assess(const Scene& scene, double v_max) {
  const Sizes z = sizes(scene);
  Stability s;
  s.v_max = v_max;
  if (!(z.r_max > 0.0)) return s;
  const ContactLaw law = mix(scene.material, scene.material);
  const double m = sphere_mass(z.r_max, scene.material.density);
  const double g = std::sqrt(dot(scene.gravity, scene.gravity));
  // The largest overlap a legitimate state can hold: the head-on impact of the two largest
  // particles at 2 v_max (pairs) or of one at v_max on a wall, or the whole weight of the
  // particles resting on one contact, whichever is larger.
  const double pair_r = 0.5 * z.r_max, pair_m = 0.5 * m;
  double delta = 0.0;
  if (v_max > 0.0)
    delta = std::max(hertz_peak_overlap(law, pair_r, pair_m, 2.0 * v_max),
                     hertz_peak_overlap(law, z.r_max, m, v_max));
  const double weight = z.total_mass * g;
  if (weight > 0.0)
    delta = std::max(
        {delta, static_overlap(law, pair_r, weight), static_overlap(law, z.r_max, weight)});
  // At least the initial overlaps a scene may start with: their springs can press another
  // contact as deep, no deeper.
  s.overlap_limit = std::max(delta / z.r_min, scene.initial_overlap_max);
  // The contact time of that fastest impact between the two smallest particles (the shortest).
  const double ms = sphere_mass(z.r_min, scene.material.density);
  s.t_hertz = v_max > 0.0 ? hertz_time(law, 0.5 * z.r_min, 0.5 * ms, 2.0 * v_max) : INFINITY;
  s.t_rayleigh = rayleigh_time(scene.material, z.r_min);
  s.dt_safe = std::min(warn_hertz * s.t_hertz, warn_rayleigh * s.t_rayleigh);
  s.dt_refuse = refuse_hertz * s.t_hertz;
  return s;
}

namespace {
std::string g3(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}
} // namespace

std::vector<std::string> check_time_step(const Scene& scene, const Stability& s) {
  std::vector<std::string> w;
  const double dt = scene.dt;
  if (dt > s.dt_refuse && !scene.force_dt)
    throw SceneError(scene.file + ": time.dt = " + g3(dt) + " s: must be <= " + g3(s.dt_refuse) +
                     " s (" + g3(refuse_hertz) + " of the Hertz contact time " + g3(s.t_hertz) +
                     " s at the fastest impact this scene can produce, " + g3(2 * s.v_max) +
                     " m/s): beyond it such impacts gain energy on average and the run explodes. " +
                     "A safe time step is " + g3(s.dt_safe) +
                     " s; checks.force_dt = true (or --force-dt) runs it anyway");
  if (dt > warn_hertz * s.t_hertz)
    w.push_back("time.dt = " + g3(dt) + " s is " + g3(dt / s.t_hertz) +
                " of the Hertz contact time at the fastest impact (" + g3(s.t_hertz) + " s at " +
                g3(2 * s.v_max) + " m/s), above " + g3(warn_hertz) +
                ": restitution and overlaps of the fastest impacts lose accuracy (safe: dt <= " +
                g3(s.dt_safe) + " s)");
  if (dt > warn_rayleigh * s.t_rayleigh)
    w.push_back("time.dt = " + g3(dt) + " s is " + g3(dt / s.t_rayleigh) +
                " of the Rayleigh time (" + g3(s.t_rayleigh) + " s), above " + g3(warn_rayleigh) +
                " (safe: dt <= " + g3(s.dt_safe) + " s)");
  return w;
}

std::string failure_advice(const Stability& s, double dt) {
  if (!(s.dt_safe > 0.0)) return "";
  if (dt > s.dt_safe)
    return "likely cause: the time step " + g3(dt) +
           " s is too large for this scene (safe: " + g3(s.dt_safe) + " s or less)";
  return "the time step " + g3(dt) + " s is within the safe range (" + g3(s.dt_safe) +
         " s): likely cause an input outside the scene's bounds (an initial speed, an insertion "
         "height or a wall placed through particles); halving dt to " +
         g3(0.5 * dt) + " s tells a time-step problem from the others";
}

void EnergyBalance::reset(const Energy& e, double external_work, std::uint64_t step) {
  started_ = true;
  low_ = e.total() - external_work;
  low_active_ = e.active();
  low_step_ = step;
}

std::string EnergyBalance::check(const Energy& e, double external_work, std::uint64_t step) {
  if (!started_) {
    reset(e, external_work, step);
    return "";
  }
  const double net = e.total() - external_work;
  if (!std::isfinite(net)) return "the energy is not finite at step " + std::to_string(step);
  // Rounding of the sums: far below any physical change.
  const double floor = 1e-12 * (std::fabs(e.gravitational) + e.active());
  const double allowance = margin_ * (e.active() + low_active_) + floor;
  const double rise = net - low_;
  worst_ = std::max(worst_, rise / allowance);
  if (rise > allowance) {
    char b[400];
    std::snprintf(b, sizeof b,
                  "energy balance broken at step %llu: the energy net of external work rose by "
                  "%.3g J since step %llu, more than the allowed %.3g of the kinetic and elastic "
                  "energy (%.3g J): the contacts created energy",
                  (unsigned long long)step, rise, (unsigned long long)low_step_, margin_,
                  e.active() + low_active_);
    return b;
  }
  if (net < low_) low_ = net, low_active_ = e.active(), low_step_ = step;
  return "";
}

} // namespace silo
