#pragma once
// Spans over the structure-of-arrays state that the hot kernels read and write. The kernels
// know nothing else about the engine: no allocation, no I/O, no scene, no protocol.
#include <cstdint>
#include <span>

#include "vec2.hpp"
#include "vec3.hpp"

namespace silo {

// The model is the state's shape: the planar model leaves the out-of-plane spans empty, the
// quasi-2D model fills them (y, vy: the centre across the box; wx, wz: the in-plane spin axes).
struct ParticleState {
  std::span<double> x, z, vx, vz, w; // position (m), velocity (m/s), spin about y (rad/s)
  std::span<const double> radius, mass;
  std::span<double> y = {}, vy = {}, wx = {}, wz = {}; // quasi-2D only
  // The radius and mass that every particle has, where they all share one (0: not known to);
  // the SIMD kernels then take them as constants instead of gathering them.
  double common_radius = 0.0, common_mass = 0.0;
  bool spatial() const { return !y.empty(); }
  ParticleState sub(std::size_t b, std::size_t e) const { // the particles [b, e)
    auto part = [&](auto sp) { return sp.empty() ? sp : sp.subspan(b, e - b); };
    return {part(x), part(z),  part(vx), part(vz), part(w),       part(radius), part(mass),
            part(y), part(vy), part(wx), part(wz), common_radius, common_mass};
  }
};

struct ParticleForces {
  std::span<double> fx, fz, t; // contact force (N) and torque about y (N m), gravity excluded
  std::span<double> fy = {}, tx = {}, tz = {};             // quasi-2D only
  ParticleForces sub(std::size_t b, std::size_t e) const { // the particles [b, e)
    auto part = [&](std::span<double> sp) { return sp.empty() ? sp : sp.subspan(b, e - b); };
    return {part(fx), part(fz), part(t), part(fy), part(tx), part(tz)};
  }
};

// Candidate pairs (memory indices) with their shear history; a pair whose spheres do not
// overlap has zero shear.
struct PairListView {
  std::span<const std::uint32_t> i, j;
  std::span<double> sx, sz;
  std::span<double> sy = {};                                  // quasi-2D only
  PairListView subrange(std::size_t b, std::size_t e) const { // the pairs [b, e)
    return {i.subspan(b, e - b), j.subspan(b, e - b), sx.subspan(b, e - b), sz.subspan(b, e - b),
            sy.empty() ? sy : sy.subspan(b, e - b)};
  }
};

// The particles a pass owns, by memory index [begin, end): it adds forces to them only (the
// pair kernels' one-pass form, when threads share the particles). All of them by default.
struct Owned {
  std::uint32_t begin = 0, end = UINT32_MAX;
  bool has(std::uint32_t q) const { return q - begin < end - begin; }
};

// A wall: a one-sided infinite line through p with unit normal n (particles live on the side
// n points to), or a segment a-b whose ends are contact points. In the quasi-2D model both
// extend along y (a plane containing the y direction; a strip whose ends are edge lines), and
// a face is the plane y = face_y with normal face_ny (+1 the front wall, -1 the back wall).
struct Wall {
  enum class Kind { plane, segment, face } kind = Kind::plane;
  Vec2 p, n;
  Vec2 a, b;
  double face_y = 0.0, face_ny = 0.0;
};

// What a force pass saw, for the engine's failure checks and logs.
struct ContactStats {
  std::uint64_t contacts = 0;     // overlapping pairs or particle-wall contacts
  double max_overlap_ratio = 0.0; // largest delta / R_min over the contacts (inf: tunnelled)
};

inline void merge(ContactStats& a, const ContactStats& b) {
  a.contacts += b.contacts;
  if (!(b.max_overlap_ratio <= a.max_overlap_ratio)) a.max_overlap_ratio = b.max_overlap_ratio;
}

} // namespace silo
