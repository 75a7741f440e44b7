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

// The scratch of the SIMD pair pass's rows (pair_forces_simd(), PairBatchArgs::rows): a row of
// doubles per particle (eight in the quasi-2D model, four in the planar one: width()), 64-byte
// aligned, zero between passes.
class ForceRows {
public:
  static constexpr std::size_t width(bool spatial) { return spatial ? 8 : 4; }
  // Room for n particles' rows of w doubles (all zero: pair_forces_simd() leaves them so); may
  // reallocate, so not while a pass runs.
  double* take(std::size_t n, std::size_t w);
  // The rows if they have room for n particles' rows of w, else null (for a pass on several
  // threads).
  double* ready(std::size_t n, std::size_t w);

private:
  std::vector<double> store_;         // the rows from the first 64-byte boundary in it
  std::size_t offset_ = 0, room_ = 0; // room_: doubles from there
};

// Adds the pair contact forces of every overlapping candidate to f, in list order (the list is
// sorted by stable particle ids, so each particle sums its forces in an order that does not
// depend on memory layout). Zeroes the shear of candidates that do not overlap. (The SIMD
// kernel adds zeros for the lanes apart: a sum that starts at +0 is never -0, so adding a zero
// of either sign leaves it unchanged, bit for bit.)
// With own: the forces go to the owned particles only, and a pair counts in the statistics
// only when its i is owned (threads that share the particles each run the pairs of their own,
// a pair across two owners in both: each pair counts once; the deepest overlap is a maximum).
ContactStats pair_forces(const ContactLaw& law, const ParticleState& p, PairListView list,
                         const ParticleForces& f, double dt, bool update_shear, Owned own = {});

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
