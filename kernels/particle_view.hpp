#pragma once
// Spans over the structure-of-arrays state that the hot kernels read and write. The kernels
// know nothing else about the engine: no allocation, no I/O, no scene, no protocol.
#include <cstdint>
#include <span>

#include "vec2.hpp"

namespace silo {

struct PlanarState {
  std::span<double> x, z, vx, vz, w; // position (m), velocity (m/s), spin about y (rad/s)
  std::span<const double> radius, mass;
};

struct PlanarForces {
  std::span<double> fx, fz, t; // contact force (N) and torque about y (N m), gravity excluded
};

// Candidate pairs (memory indices) with their shear history; a pair whose spheres do not
// overlap has zero shear.
struct PairListView {
  std::span<const std::uint32_t> i, j;
  std::span<double> sx, sz;
};

// A wall of the planar model: a one-sided infinite line through p with unit normal n
// (particles live on the side n points to), or a segment a-b whose ends are contact points.
struct Wall {
  enum class Kind { plane, segment } kind = Kind::plane;
  Vec2 p, n;
  Vec2 a, b;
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
