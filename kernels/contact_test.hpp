#pragma once
// The one definition of "in contact", shared by the engine's kernels and the replay's contact
// matrix: squared centre distance strictly below the squared sum of radii, as LIGGGHTS tests it;
// and of a contact's point (SPEC section 5), shared by the replay and the engine's check mode.
#include <cmath>

namespace silo {

inline bool in_contact(double dx, double dz, double radsum) {
  return dx * dx + dz * dz < radsum * radsum;
}
// The quasi-2D model's (x, y, z) distance.
inline bool in_contact(double dx, double dy, double dz, double radsum) {
  return dx * dx + dy * dy + dz * dz < radsum * radsum;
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

// The same in 3-D (quasi-2D model): the point (x, z of it are the window's coordinates).
struct Point3 {
  double x, y, z;
};
inline Point3 contact_point(double xa, double ya, double za, double ra, double xb, double yb,
                            double zb, double rb) {
  const double dx = xb - xa, dy = yb - ya, dz = zb - za;
  const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
  const double s = dist > 0 ? (ra - 0.5 * (ra + rb - dist)) / dist : 0.0;
  return {xa + s * dx, ya + s * dy, za + s * dz};
}

} // namespace silo
