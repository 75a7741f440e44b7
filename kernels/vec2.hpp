#pragma once
// Planar vectors. The planar model keeps the x-z plane of a right-handed (x, y, z) frame:
// positions and velocities are (x, z), spins are the y component. The cross products below
// are the 3-D ones restricted to that plane, written out so that every operation is the one
// a 3-D evaluation performs (terms that are exactly zero dropped), which keeps the planar
// arithmetic identical to a 3-D code's on the same planar data.

namespace silo {

struct Vec2 {
  double x = 0.0, z = 0.0;
};

inline Vec2 operator+(Vec2 a, Vec2 b) {
  return {a.x + b.x, a.z + b.z};
}
inline Vec2 operator-(Vec2 a, Vec2 b) {
  return {a.x - b.x, a.z - b.z};
}
inline Vec2 operator*(double s, Vec2 a) {
  return {s * a.x, s * a.z};
}
inline Vec2 operator-(Vec2 a) {
  return {-a.x, -a.z};
}
inline Vec2 operator/(Vec2 a, double s) {
  return {a.x / s, a.z / s};
}
inline double dot(Vec2 a, Vec2 b) {
  return a.x * b.x + a.z * b.z;
}

// (a x b)_y for in-plane a, b: the only non-zero component.
inline double cross(Vec2 a, Vec2 b) {
  return a.z * b.x - a.x * b.z;
}

// (w e_y) x a for an in-plane a: stays in the plane.
inline Vec2 cross(double wy, Vec2 a) {
  return {wy * a.z, -(wy * a.x)};
}

} // namespace silo
