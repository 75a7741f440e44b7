#pragma once
// The area of a union of discs inside axis-aligned rectangles, exactly: by Green's theorem,
// area = the integral of x dz around the boundary of (union ∩ rectangle), counter-clockwise.
// That boundary is made of the discs' exposed arcs (not inside any other disc) that lie in the
// rectangle, each integrated in closed form, and of the rectangle's vertical edges where they
// run inside the union (the horizontal edges have dz = 0), whose covered lengths are 1-D
// interval unions of the discs' chords. No sampling: the result is exact up to floating-point
// rounding (the quasi-2D packing fraction, docs/replay.md; tests/replay/test_quasi2d.cpp
// checks it against closed forms and an independent scanline integration).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace silo {

class DiscUnion {
public:
  struct Rect {
    double x0, x1, z0, z1;
  };
  static constexpr Rect everywhere = {-INFINITY, INFINITY, -INFINITY, INFINITY};
  // The discs (centres x, z and radii r, n of them) and pairs (a[k], b[k]) of disc indices
  // among which every pair of overlapping discs appears (pairs that do not overlap, and either
  // order, are allowed). The arrays are read during build() only. `within`: the areas will be
  // asked only of rectangles inside it (the arcs of discs that do not reach it are skipped).
  void build(const double* x, const double* z, const double* r, std::size_t n,
             const std::uint32_t* a, const std::uint32_t* b, std::size_t m,
             Rect within = everywhere);
  // The same, finding the overlapping pairs by testing all of them (small sets, tests).
  void build(const std::vector<double>& x, const std::vector<double>& z,
             const std::vector<double>& r);
  // Area of the union of the discs inside [x0, x1] x [z0, z1] (x0 < x1, z0 < z1; inside the
  // rectangle `within` of build()).
  double area_in_rect(double x0, double x1, double z0, double z1);
  std::size_t size() const { return x_.size(); }

private:
  struct Arc {
    double lo, hi; // angles, 0 <= lo <= hi <= 2 pi
  };
  std::vector<double> x_, z_, r_;
  std::vector<std::uint8_t> hidden_; // inside another disc entirely
  // Per disc, the arcs of its circle covered by other discs: arcs_[start_[i] .. start_[i+1]).
  std::vector<std::uint32_t> start_;
  std::vector<Arc> arcs_;
  std::vector<std::uint32_t> first_, second_, count_; // build scratch
  std::vector<Arc> scratch_;
  std::vector<std::pair<double, double>> chords_;
};

} // namespace silo
