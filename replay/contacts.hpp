#pragma once
// The contact matrix of a recorded frame, from positions and radii with the engine's own
// contact test (kernels/contact_test.hpp through the cell grid's scan at zero skin), and the
// contact point of a pair as SPEC section 5 defines it.
#include <cmath>
#include <cstdint>
#include <vector>

#include "cell_grid.hpp" // pair_key
#include "contact_test.hpp"
#include "trajectory.hpp"

namespace silo {

class ContactFinder {
public:
  // The pairs in contact in the frame, as sorted keys pair_key(id_a, id_b) of stable ids
  // (frames list their ids in ascending order). radius_by_id: the trajectory header's radii.
  // A cell grid of side 2 R_max scanned over half shells, then a counting sort by the lower
  // particle (memory order is id order), so no comparison sort of all the keys.
  void find(const Frame& f, const std::vector<double>& radius_by_id,
            std::vector<std::uint64_t>& keys);
  // Radii of the frame's particles (memory order of the frame), from the last find().
  const std::vector<double>& radius() const { return r_; }
  // The frame positions (lower id, higher id) of each key of the last find().
  const std::vector<std::uint32_t>& first() const { return lo_; }
  const std::vector<std::uint32_t>& second() const { return hi_; }

private:
  std::vector<double> r_;
  std::vector<std::uint32_t> cell_, start_, order_, fill_, lo_, hi_, raw_lo_, raw_hi_, bucket_;
};

inline std::uint32_t key_lo(std::uint64_t k) {
  return std::uint32_t(k >> 32);
}
inline std::uint32_t key_hi(std::uint64_t k) {
  return std::uint32_t(k & 0xffffffffu);
}

// The contact point of discs a (centre xa, za, radius ra) and b: on the line of centres at
// distance ra - delta/2 from a, delta = ra + rb - |b - a| (symmetric in a and b).
struct Point {
  double x, z;
};
inline Point contact_point(double xa, double za, double ra, double xb, double zb, double rb) {
  const double dx = xb - xa, dz = zb - za;
  const double dist = std::sqrt(dx * dx + dz * dz);
  const double s = dist > 0 ? (ra - 0.5 * (ra + rb - dist)) / dist : 0.0;
  return {xa + s * dx, za + s * dz};
}

} // namespace silo
