#pragma once
// The contact matrix of a recorded frame, from positions and radii with the engine's own
// contact test (kernels/contact_test.hpp, which also defines a contact's point): in the
// planar model on the x-z distance, in the quasi-2D model (frames that carry y) on the 3-D
// distance. The cell grid is in x-z: its candidates are a superset for both.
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
  // projected: in a quasi-2D frame, also collect the pairs whose discs projected onto the x-z
  // plane overlap (projected_first(), projected_second()).
  void find(const Frame& f, const std::vector<double>& radius_by_id,
            std::vector<std::uint64_t>& keys, bool projected = false);
  // Radii of the frame's particles (memory order of the frame), from the last find().
  const std::vector<double>& radius() const { return r_; }
  // The frame positions (lower id, higher id) of each key of the last find().
  const std::vector<std::uint32_t>& first() const { return lo_; }
  const std::vector<std::uint32_t>& second() const { return hi_; }
  // The frame positions of the pairs whose x-z projections overlap (|x-z distance| < R_i +
  // R_j; a superset of the contacts), from the last find() of a quasi-2D frame with
  // projected = true; in no particular order.
  const std::vector<std::uint32_t>& projected_first() const { return proj_a_; }
  const std::vector<std::uint32_t>& projected_second() const { return proj_b_; }

private:
  std::vector<double> r_;
  std::vector<std::uint32_t> cell_, start_, order_, fill_, lo_, hi_, raw_lo_, raw_hi_, bucket_,
      proj_a_, proj_b_;
};

inline std::uint32_t key_lo(std::uint64_t k) {
  return std::uint32_t(k >> 32);
}
inline std::uint32_t key_hi(std::uint64_t k) {
  return std::uint32_t(k & 0xffffffffu);
}

} // namespace silo
