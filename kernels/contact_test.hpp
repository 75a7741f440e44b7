#pragma once
// The one definition of "in contact", shared by the engine's kernels and the replay's contact
// matrix: squared centre distance strictly below the squared sum of radii, as LIGGGHTS tests it.

namespace silo {

inline bool in_contact(double dx, double dz, double radsum) {
  return dx * dx + dz * dz < radsum * radsum;
}

} // namespace silo
