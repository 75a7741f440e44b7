#pragma once
// Where a sphere touches a wall: the one geometric definition shared by the force kernel and
// the scene validation.
#include <cmath>

#include "particle_view.hpp"

namespace silo {

// d points from the wall's contact point to the centre x; r = |d| (for a plane, the signed
// distance along its normal, negative behind it).
struct WallContact {
  Vec2 d;
  double r;
};

inline WallContact wall_contact(const Wall& wall, Vec2 x) {
  if (wall.kind == Wall::Kind::plane) {
    const double dist = dot(x - wall.p, wall.n);
    return {dist * wall.n, dist};
  }
  // Segment: the closest point of a-b to x; past either end that is the end point itself, so
  // an end acts as a point contact (a cap), and the normal turns continuously around it.
  const Vec2 ab = wall.b - wall.a;
  double s = dot(x - wall.a, ab) / dot(ab, ab);
  s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
  const Vec2 d = x - (wall.a + s * ab);
  return {d, std::sqrt(dot(d, d))};
}

// In contact iff the distance is below the radius; for a segment the test is on squared
// distances, as for pairs.
inline bool wall_touches(const Wall& wall, const WallContact& c, double radius) {
  if (wall.kind == Wall::Kind::plane) return c.r < radius;
  return dot(c.d, c.d) < radius * radius;
}

} // namespace silo
