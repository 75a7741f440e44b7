#pragma once
// Where the method fails, and how a run notices: the bounds a scene's physics sets on the
// time step and on the overlaps (docs/speed-vs-accuracy.md, "Where each method fails" and
// "Run-time checks"), and the energy-balance check. Policy only; no kernel knows about it.
#include <cstdint>
#include <string>
#include <vector>

#include "material.hpp"

namespace silo {

struct Scene;

// Hertz estimates for one contact of effective radius r_star and mass m_star (Y* from law):
// the elastic contact time and peak overlap of a head-on impact at relative speed v, and the
// overlap that carries a static load.
double hertz_time(const ContactLaw& law, double r_star, double m_star, double v);
double hertz_peak_overlap(const ContactLaw& law, double r_star, double m_star, double v);
double static_overlap(const ContactLaw& law, double r_star, double force);
// The Rayleigh time of a sphere of this radius.
double rayleigh_time(const Material& m, double radius);

// The fractions the start-up check holds the time step to, from the collision scan of
// docs/speed-vs-accuracy.md (perf/stability_scan: head-on impacts at 0.3-3 m/s, pairs and
// walls, 16 contact phases each): some impacts gain energy from dt = 0.34 of the elastic
// Hertz time on, the average impact from 0.43 to 0.48 on. A warning above warn_hertz of the Hertz
// time at the fastest impact (restitution already 14 % off there) or above warn_rayleigh of the
// Rayleigh time; a refusal above refuse_hertz, where the fastest impacts gain energy on
// average and a run full of them explodes.
inline constexpr double warn_hertz = 0.2, warn_rayleigh = 0.25, refuse_hertz = 0.5;

struct Stability {
  double v_max = 0.0;         // m/s: the fastest a particle can move (energy bound)
  double overlap_limit = 0.0; // delta / R_min beyond which a state is a numerical failure
  double t_hertz = 0.0;       // s: elastic Hertz time of a pair impact at 2 v_max
  double t_rayleigh = 0.0;    // s: Rayleigh time of the smallest particle
  double dt_safe = 0.0;       // s: the largest dt that draws no warning
  double dt_refuse = 0.0;     // s: above it the run is refused unless forced
};

// The bounds for a scene whose particles never move faster than v_max (m/s).
Stability assess(const Scene& scene, double v_max);
// The fastest speed the scene can produce: for a silo, free fall from `top` (m; the highest
// insertion, at least the silo height) at the largest insertion speed; for an explicit scene,
// the largest initial speed (spin energy included: sqrt(|v|^2 + 2/5 R^2 |w|^2)) plus free fall
// over the whole run.
double fastest_speed(const Scene& scene, double top = 0.0);

// Start-up warnings on the time step (empty when dt is safe); throws SceneError when dt is
// above dt_refuse and the scene does not force it.
std::vector<std::string> check_time_step(const Scene& scene, const Stability& s);

// The mechanical energy of the system (J) as the world measures it.
struct Energy {
  double kinetic = 0.0;       // translational and rotational
  double gravitational = 0.0; // -sum m g.x
  double elastic = 0.0;       // normal Hertz and tangential springs of the contacts
  double total() const { return kinetic + gravitational + elastic; }
  double active() const { return kinetic + elastic; } // what the integrator can get wrong
};

// The balance: contacts only dissipate and gravity is conservative, so the energy net of the
// work done from outside (insertions, teleports, walls changed), E - W, never rises. A rise
// above its lowest value by more than margin * (active energy now + at that lowest point)
// ("active" = kinetic + elastic, what the integrator can get wrong) is a failure: energy
// created, fast or slowly. (A two-sided balance against the dissipation the contacts report
// was tried and measured: docs/speed-vs-accuracy.md, "What the balance does not see".)
class EnergyBalance {
public:
  explicit EnergyBalance(double margin = 0.05) : margin_(margin) {}
  // Starts afresh (a run's start, a resume).
  void reset(const Energy& e, double external_work, std::uint64_t step);
  // Checks a new state; returns an empty string or what broke.
  std::string check(const Energy& e, double external_work, std::uint64_t step);
  double margin() const { return margin_; }
  double worst() const { return worst_; } // largest rise seen, in units of the allowance

private:
  double margin_;
  bool started_ = false;
  double low_ = 0.0, low_active_ = 0.0; // lowest net energy and the active energy then
  std::uint64_t low_step_ = 0;
  double worst_ = 0.0;
};

// A failure message's advice: the likely cause and a safe time step.
std::string failure_advice(const Stability& s, double dt);

} // namespace silo
