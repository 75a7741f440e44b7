#pragma once
// Force kernels over spans: pair contacts from a candidate list, then particle-wall contacts.
// Scalar reference implementations; they are the specification the SIMD twins must match.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "material.hpp"
#include "particle_view.hpp"

namespace silo {

// Adds the pair contact forces of every overlapping candidate to f, in list order (the list is
// sorted by stable particle ids, so each particle sums its forces in an order that does not
// depend on memory layout). Zeroes the shear of candidates that do not overlap.
// With own: the forces go to the owned particles only, and a pair counts in the statistics
// only when its i is owned (threads that share the particles each run the pairs of their own,
// a pair across two owners in both: each pair counts once; the deepest overlap is a maximum).
ContactStats pair_forces(const ContactLaw& law, const ParticleState& p, PairListView list,
                         const ParticleForces& f, double dt, bool update_shear, Owned own = {});

// The contact law on the pairs [begin, end) of the list, without adding the forces: each
// side of each pair goes to its slot, where its particle's sum will read it (the two-pass form
// that threads share: the pairs in parallel, then every particle sums its slots in list order,
// accumulate_pairs). Shear as pair_forces(). A pair apart writes zeros: a sum that starts at
// +0 is never -0, so adding +0 leaves it unchanged, bit for bit, and the sums need no test.
struct PairSlot {
  double fx, fz, t; // the force and torque on this side's particle
};
struct PairSlot3 { // the quasi-2D model's (t: the y torque, as in PairSlot)
  double fx, fy, fz, tx, t, tz;
};
// The model's slots: slots (planar) or slots3 (quasi-2D, ParticleState::spatial()).
struct PairResults {
  std::span<PairSlot> slots;
  std::span<const std::uint32_t> slot_of; // 2k: pair k's i side, 2k + 1: its j side
  std::span<PairSlot3> slots3 = {};
};
ContactStats pair_results(const ContactLaw& law, const ParticleState& p, PairListView list,
                          const PairResults& r, std::size_t begin, std::size_t end, double dt,
                          bool update_shear);

// The slots of each particle, one per pair it belongs to, in ascending pair order: particle
// q's are slots start[q] .. start[q + 1]; slot_of as PairResults' (size 2 pairs).
void pair_incidence(std::span<const std::uint32_t> i, std::span<const std::uint32_t> j,
                    std::size_t particles, std::vector<std::uint32_t>& start,
                    std::vector<std::uint32_t>& slot_of);

// Sets the forces and torques of particles [begin, end) to the sum of their slots in order:
// the same additions, in the same order, as pair_forces() makes.
void accumulate_pairs(std::span<const std::uint32_t> start, std::span<const PairSlot> slots,
                      const ParticleForces& f, std::size_t begin, std::size_t end);
void accumulate_pairs(std::span<const std::uint32_t> start, std::span<const PairSlot3> slots,
                      const ParticleForces& f, std::size_t begin, std::size_t end);

// One wall's per-particle shear history (y: quasi-2D only).
struct ShearView {
  std::span<double> x, z, y = {};
  ShearView sub(std::size_t b, std::size_t e) const { // the particles [b, e)
    return {x.subspan(b, e - b), z.subspan(b, e - b), y.empty() ? y : y.subspan(b, e - b)};
  }
};

// Zeroes the shear of every candidate pair that does not overlap (done at each rebuild; it
// only matters with ContactLaw::keep_shear_until_rebuild).
void forget_separated(const ParticleState& p, PairListView list);

// Adds the forces of one wall on the particles listed in near (memory indices; every other
// particle must be out of the wall's reach: wall_near_list); s is that wall's per-particle
// shear. Each of out_fx, out_fz that is not empty receives that component of each listed
// particle's force from this wall.
ContactStats wall_forces(const ContactLaw& law, const Wall& wall, const ParticleState& p,
                         std::span<const std::uint32_t> near, const ShearView& s,
                         const ParticleForces& f, double dt, bool update_shear,
                         std::span<double> out_fx = {}, std::span<double> out_fz = {});

// Whether a particle at distance r from a wall stays in its near list: unless surely apart
// (NaN and a centre behind a plane are kept: the kernel reports them).
inline bool within_reach(double r, double radius, double reach) {
  return !(r > radius + reach);
}

// The particles within their radius plus reach of the wall (reach: the skin, since no
// particle moves more than half of it between rebuilds); the others get zero shear and
// out_fx (not touching, the full kernel would zero them too).
void wall_near_list(const Wall& wall, const ParticleState& p, double reach,
                    std::vector<std::uint32_t>& near, const ShearView& s,
                    std::span<double> out_fx = {});

// The elastic energy (J) stored in the overlapping pairs of the list, or (only < size) in the
// pairs that include the particle of memory index `only`.
double pair_elastic_energy(const ContactLaw& law, const ParticleState& p, PairListView list,
                           std::size_t only = SIZE_MAX);
// The elastic energy stored in one wall's contacts with every particle (s: its shear).
double wall_elastic_energy(const ContactLaw& law, const Wall& wall, const ParticleState& p,
                           const ShearView& s, std::size_t only = SIZE_MAX);

} // namespace silo
