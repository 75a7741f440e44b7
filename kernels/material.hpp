#pragma once
// Material constants of the Hertz-Mindlin model, computed once per material pair, exactly as
// LIGGGHTS 3.8 global_properties.cpp mixes them (shared/contact-model.md, "Material constants").
#include <cmath>
#include <numbers>

namespace silo {

struct Material {
  double density = 2500.0;     // kg/m^3
  double youngs_modulus = 5e6; // Pa
  double poisson_ratio = 0.45; // -
  double restitution = 0.3;    // -
  double friction = 0.5;       // -
};

// The per-pair constants the contact law needs.
struct ContactLaw {
  double y_star = 0.0;            // effective Young's modulus Y*, Pa
  double g_star = 0.0;            // effective shear modulus G*, Pa
  double beta = 0.0;              // ln(e) / sqrt(ln(e)^2 + pi^2), negative for e < 1
  double mu = 0.0;                // Coulomb friction coefficient
  bool limit_force = false;       // F_n = max(F_n, 0); LIGGGHTS default off
  bool tangential_damping = true; // gamma_t on the sticking branch; LIGGGHTS default on
  // false (the specification): a pair forgets its shear as soon as it stops overlapping.
  // true: it keeps it until the next candidate-list rebuild at which it is apart, which is
  // what LIGGGHTS 3.8 does with its default contactDistanceFactor (see
  // docs/contact-model.md, "LIGGGHTS keeps the shear of separated pairs").
  bool keep_shear_until_rebuild = false;
};

// 1/Y* = (1-nu_i^2)/Y_i + (1-nu_j^2)/Y_j ; 1/G* = 2(2-nu_i)(1+nu_i)/Y_i + 2(2-nu_j)(1+nu_j)/Y_j
// Restitution and friction are properties of the pair; with one material both are the
// material's own.
inline ContactLaw mix(const Material& a, const Material& b) {
  ContactLaw law;
  law.y_star = 1.0 / ((1.0 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus +
                      (1.0 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus);
  law.g_star = 1.0 / (2.0 * (2.0 - a.poisson_ratio) * (1.0 + a.poisson_ratio) / a.youngs_modulus +
                      2.0 * (2.0 - b.poisson_ratio) * (1.0 + b.poisson_ratio) / b.youngs_modulus);
  const double e = a.restitution; // the pair's restitution (one material: its own)
  const double log_e = std::log(e);
  law.beta = log_e / std::sqrt(log_e * log_e + std::numbers::pi * std::numbers::pi);
  law.mu = a.friction;
  return law;
}

// Sphere mass as LIGGGHTS' `set density` computes it: 4 pi / 3 r^3 rho.
inline double sphere_mass(double radius, double density) {
  return 4.0 * std::numbers::pi / 3.0 * radius * radius * radius * density;
}

} // namespace silo
