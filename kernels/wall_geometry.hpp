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

// A plane's signed distance; a segment a-b's offset from its closest point to x (ab = b - a,
// ab2 = |ab|^2), the closest point past either end being the end point itself, so that an end
// acts as a point contact (a cap), and the normal turns continuously around it.
inline double plane_distance(const Wall& wall, Vec2 x) {
  return dot(x - wall.p, wall.n);
}
inline Vec2 segment_offset(Vec2 a, Vec2 ab, double ab2, Vec2 x) {
  double s = dot(x - a, ab) / ab2;
  s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
  return x - (a + s * ab);
}

inline WallContact wall_contact(const Wall& wall, Vec2 x) {
  if (wall.kind == Wall::Kind::plane) {
    const double dist = plane_distance(wall, x);
    return {dist * wall.n, dist};
  }
  const Vec2 ab = wall.b - wall.a;
  const Vec2 d = segment_offset(wall.a, ab, dot(ab, ab), x);
  return {d, std::sqrt(dot(d, d))};
}

// In contact iff the distance is below the radius; for a segment the test is on squared
// distances, as for pairs.
inline bool wall_touches(const Wall& wall, const WallContact& c, double radius) {
  if (wall.kind != Wall::Kind::segment) return c.r < radius;
  return dot(c.d, c.d) < radius * radius;
}

// The same in 3-D (quasi-2D model). A plane or a strip extends along y, so its contact point
// lies at the centre's y and d has no y component; a face gives d along y.
struct WallContact3 {
  Vec3 d;
  double r;
};

inline double face_distance(const Wall& wall, double y) {
  return (y - wall.face_y) * wall.face_ny;
}

inline WallContact3 wall_contact(const Wall& wall, Vec3 x) {
  if (wall.kind == Wall::Kind::face) {
    const double dist = face_distance(wall, x.y);
    return {{0.0, dist * wall.face_ny, 0.0}, dist};
  }
  const WallContact c = wall_contact(wall, Vec2{x.x, x.z});
  return {{c.d.x, 0.0, c.d.z}, c.r};
}

inline bool wall_touches(const Wall& wall, const WallContact3& c, double radius) {
  if (wall.kind != Wall::Kind::segment) return c.r < radius;
  return dot(c.d, c.d) < radius * radius;
}

// The quasi-2D model's front (y = -depth/2, normal +y) and back (y = +depth/2, normal -y)
// walls, in that order.
inline Wall front_wall(double depth) {
  return {Wall::Kind::face, {}, {}, {}, {}, -0.5 * depth, 1.0};
}
inline Wall back_wall(double depth) {
  return {Wall::Kind::face, {}, {}, {}, {}, 0.5 * depth, -1.0};
}

} // namespace silo
