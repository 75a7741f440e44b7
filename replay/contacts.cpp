#include "contacts.hpp"

#include <algorithm>

namespace silo {

void ContactFinder::find(const Frame& f, const std::vector<double>& radius_by_id,
                         std::vector<std::uint64_t>& keys) {
  const std::size_t n = f.size();
  r_.resize(n);
  double rmax = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    r_[k] = f.id[k] < radius_by_id.size() ? radius_by_id[f.id[k]] : 0.0;
    rmax = std::max(rmax, r_[k]);
  }
  keys.clear();
  if (n < 2 || rmax <= 0) return;
  grid_.build(f.x, f.z, 2 * rmax);
  // Skin 0: the scan's test is then exactly in_contact(dx, dz, R_i + R_j).
  grid_.candidate_pairs(f.x, f.z, r_, f.id, 0.0, keys);
  std::sort(keys.begin(), keys.end());
}

} // namespace silo
