#pragma once
// Vectors of the quasi-2D model: (x, y, z) of a right-handed frame, z up, y across the box
// (the front and back walls are planes y = const). The operations are the ones LIGGGHTS'
// vector helpers perform, in the same order (cross products component by component), so that
// hertz_mindlin<Vec3, Vec3> evaluates a contact as LIGGGHTS does.

namespace silo {

struct Vec3 {
  double x = 0.0, y = 0.0, z = 0.0;
};

inline Vec3 operator+(Vec3 a, Vec3 b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
inline Vec3 operator-(Vec3 a, Vec3 b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline Vec3 operator*(double s, Vec3 a) {
  return {s * a.x, s * a.y, s * a.z};
}
inline Vec3 operator-(Vec3 a) {
  return {-a.x, -a.y, -a.z};
}
inline Vec3 operator/(Vec3 a, double s) {
  return {a.x / s, a.y / s, a.z / s};
}
inline double dot(Vec3 a, Vec3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline Vec3 where(bool c, Vec3 a, Vec3 b) {
  return c ? a : b;
}

} // namespace silo
