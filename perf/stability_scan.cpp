// Head-on collisions through the engine against the contact ODE, over the time step: the
// collision half of docs/speed-vs-accuracy.md. For each impact speed and dt it runs the
// collision at `phases` sub-step phases of the first contact (the gap is (k + f) v dt) and
// prints one CSV row: restitution (mean, least, greatest over the phases) against the ODE's,
// the peak overlap against the elastic Hertz bound, steps in contact, and the cost.
//   stability_scan [phases] > collisions.csv
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "collide.hpp"
#include "contact_ode.hpp"
#include "stability.hpp"

using namespace silo;

int main(int argc, char** argv) {
  const int phases = argc > 1 ? std::atoi(argv[1]) : 16;
  const double e = 0.3, mu = 0.5, R = 0.5e-3;
  const Material mat;
  const ContactLaw law = mix(mat, mat);
  const double m = sphere_mass(R, mat.density);
  std::printf("kind,v,dt,dt_over_hertz,steps_per_contact,e_ode,e_mean,e_min,e_max,e_rms_error,"
              "overlap_over_elastic,gains_energy_some,gains_energy_all,phases_past_a_radius\n");
  // 3.0 m/s: the fastest pair impact of the reference silo (2 v_max, engine/stability.hpp).
  for (double v : {3.0, 1.0, 0.3}) {
    for (int wall = 0; wall < 2; ++wall) {
      const double r_star = wall ? R : 0.5 * R, m_star = wall ? m : 0.5 * m;
      const double t_el = hertz_time(law, r_star, m_star, v);
      const double d_el = hertz_peak_overlap(law, r_star, m_star, v);
      const double e_ode = test::contact_ode(e, v, r_star, m_star, law.y_star).e;
      for (double dt : {1e-6, 2e-6, 5e-6, 1e-5, 1.5e-5, 2e-5, 2.5e-5, 3e-5, 3.5e-5, 4e-5, 4.5e-5,
                        5e-5, 6e-5, 7e-5, 8e-5, 1e-4, 1.2e-4}) {
        double sum = 0, lo = INFINITY, hi = 0, sq = 0, ov = 0, steps = 0;
        int failed = 0;
        for (int k = 0; k < phases; ++k) {
          const double gap = 1.0 + double(k) / phases;
          const auto c = test::collide(test::collision_scene(wall, v, dt, e, mu, gap), 1000000);
          sum += c.e_eff, lo = std::min(lo, c.e_eff), hi = std::max(hi, c.e_eff);
          sq += (c.e_eff - e_ode) * (c.e_eff - e_ode);
          ov = std::max(ov, c.max_overlap / d_el);
          steps += c.steps_in_contact;
          failed += c.failed;
        }
        std::printf("%s,%g,%g,%.4g,%.3g,%.5f,%.5f,%.5f,%.5f,%.4g,%.4f,%d,%d,%d\n",
                    wall ? "wall" : "pair", v, dt, dt / t_el, steps / phases, e_ode, sum / phases,
                    lo, hi, std::sqrt(sq / phases) / e_ode, ov, hi > 1.0, lo > 1.0, failed);
      }
    }
  }
}
