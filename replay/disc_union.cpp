#include "disc_union.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace silo {

namespace {

constexpr double two_pi = 2 * std::numbers::pi;

// Appends the arc of angles centre +- half (half >= 0), as one or two arcs within [0, 2 pi].
template <class Arcs> void add_arc(Arcs& out, double centre, double half) {
  if (half >= std::numbers::pi) {
    out.push_back({0.0, two_pi});
    return;
  }
  double lo = centre - half;
  while (lo < 0) lo += two_pi;
  while (lo >= two_pi) lo -= two_pi;
  const double hi = lo + 2 * half;
  if (hi <= two_pi) {
    out.push_back({lo, hi});
  } else {
    out.push_back({lo, two_pi});
    out.push_back({0.0, hi - two_pi});
  }
}

} // namespace

void DiscUnion::build(const double* x, const double* z, const double* r, std::size_t n,
                      const std::uint32_t* a, const std::uint32_t* b, std::size_t m, Rect within) {
  x_.assign(x, x + n), z_.assign(z, z + n), r_.assign(r, r + n);
  hidden_.assign(n, 0);
  // Discs that do not reach `within` never contribute arcs (area_in_rect skips them by their
  // bounding box): none are computed for them. Their chords still count on the edges.
  auto reaches = [&](std::uint32_t i) {
    return x_[i] + r_[i] > within.x0 && x_[i] - r_[i] < within.x1 && z_[i] + r_[i] > within.z0 &&
           z_[i] - r_[i] < within.z1;
  };
  // The arc of disc i's circle inside disc j: centred on the direction of j, half-width from
  // the law of cosines. Collected as (owner, arc), then grouped by owner.
  first_.clear(), scratch_.clear();
  auto cover = [&](std::uint32_t i, std::uint32_t j, double dx, double dz, double dist) {
    const double ri = r_[i], rj = r_[j];
    if (dist <= rj - ri) {
      // i lies inside j (tangency included). Two identical discs: the later one is hidden.
      if (dist > 0 || ri != rj || i > j) hidden_[i] = 1;
      return;
    }
    if (dist <= ri - rj) return; // j inside i covers none of i's circle
    const double c = std::clamp((ri * ri + dist * dist - rj * rj) / (2 * ri * dist), -1.0, 1.0);
    const std::size_t before = scratch_.size();
    add_arc(scratch_, std::atan2(dz, dx), std::acos(c));
    first_.insert(first_.end(), scratch_.size() - before, i);
  };
  for (std::size_t k = 0; k < m; ++k) {
    const std::uint32_t i = a[k], j = b[k];
    if (i == j || i >= n || j >= n) continue;
    const double dx = x_[j] - x_[i], dz = z_[j] - z_[i];
    const double dist = std::sqrt(dx * dx + dz * dz);
    if (dist >= r_[i] + r_[j]) continue;
    if (reaches(i)) cover(i, j, dx, dz, dist);
    if (reaches(j)) cover(j, i, -dx, -dz, dist);
  }
  // Group by owner (counting sort), then sort and merge each disc's arcs.
  count_.assign(n + 1, 0);
  for (auto i : first_) ++count_[i + 1];
  for (std::size_t i = 0; i < n; ++i) count_[i + 1] += count_[i];
  std::vector<Arc> grouped(scratch_.size());
  {
    std::vector<std::uint32_t> fill(count_.begin(), count_.end() - 1);
    for (std::size_t k = 0; k < scratch_.size(); ++k) grouped[fill[first_[k]]++] = scratch_[k];
  }
  start_.assign(n + 1, 0);
  arcs_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    auto b0 = grouped.begin() + count_[i], b1 = grouped.begin() + count_[i + 1];
    std::sort(b0, b1, [](const Arc& p, const Arc& q) { return p.lo < q.lo; });
    const std::size_t s = arcs_.size();
    for (auto it = b0; it != b1; ++it) {
      if (arcs_.size() > s && it->lo <= arcs_.back().hi)
        arcs_.back().hi = std::max(arcs_.back().hi, it->hi);
      else
        arcs_.push_back(*it);
    }
    // A circle covered all round has no exposed arc (its disc may still hold a hole of the
    // others' union, whose boundary arcs it covers: nothing of it is boundary either).
    if (arcs_.size() == s + 1 && arcs_[s].lo <= 0.0 && arcs_[s].hi >= two_pi) hidden_[i] = 1;
    if (hidden_[i]) arcs_.resize(s);
    start_[i + 1] = std::uint32_t(arcs_.size());
  }
  scratch_.clear();
}

void DiscUnion::build(const std::vector<double>& x, const std::vector<double>& z,
                      const std::vector<double>& r) {
  const std::size_t n = std::min({x.size(), z.size(), r.size()});
  std::vector<std::uint32_t> a, b;
  for (std::uint32_t i = 0; i < n; ++i)
    for (std::uint32_t j = i + 1; j < n; ++j) a.push_back(i), b.push_back(j);
  build(x.data(), z.data(), r.data(), n, a.data(), b.data(), a.size());
}

double DiscUnion::area_in_rect(double x0, double x1, double z0, double z1) {
  // The integral of (x - ox) dz (the origin at the rectangle's centre keeps the terms small).
  const double ox = 0.5 * (x0 + x1), pi = std::numbers::pi;
  double area = 0.0;
  const std::size_t n = x_.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double x = x_[i], z = z_[i], r = r_[i];
    if (hidden_[i] || r <= 0 || x + r <= x0 || x - r >= x1 || z + r <= z0 || z - r >= z1) continue;
    scratch_.assign(arcs_.begin() + start_[i], arcs_.begin() + start_[i + 1]);
    // The circle outside the rectangle: beyond each edge an arc centred on its outward normal
    // (the bounding-box test above keeps every u below 1 in magnitude on the far side).
    if (const double u = (x1 - x) / r; u < 1) add_arc(scratch_, 0.0, std::acos(u));
    if (const double u = (x0 - x) / r; u > -1) add_arc(scratch_, pi, pi - std::acos(u));
    if (const double u = (z1 - z) / r; u < 1) add_arc(scratch_, 0.5 * pi, std::acos(u));
    if (const double u = (z0 - z) / r; u > -1) add_arc(scratch_, 1.5 * pi, pi - std::acos(u));
    std::sort(scratch_.begin(), scratch_.end(),
              [](const Arc& p, const Arc& q) { return p.lo < q.lo; });
    // Exposed arcs [a, b]: x = x + r cos t, dz = r cos t dt.
    auto exposed = [&](double a, double b) {
      area += (x - ox) * r * (std::sin(b) - std::sin(a)) +
              0.5 * r * r * ((b - a) + 0.5 * (std::sin(2 * b) - std::sin(2 * a)));
    };
    double cur = 0.0;
    for (const Arc& c : scratch_) {
      if (c.lo > cur) exposed(cur, c.lo);
      cur = std::max(cur, c.hi);
    }
    if (cur < two_pi) exposed(cur, two_pi);
  }
  scratch_.clear();
  // The vertical edges inside the union: up at x1, down at x0.
  auto covered = [&](double X) {
    chords_.clear();
    for (std::size_t i = 0; i < n; ++i) {
      const double dx = X - x_[i], r = r_[i];
      if (std::fabs(dx) >= r) continue;
      const double h = std::sqrt(r * r - dx * dx);
      const double lo = std::max(z0, z_[i] - h), hi = std::min(z1, z_[i] + h);
      if (hi > lo) chords_.push_back({lo, hi});
    }
    std::sort(chords_.begin(), chords_.end());
    double len = 0.0, a = 0.0, b = 0.0;
    bool open = false;
    for (const auto& [lo, hi] : chords_) {
      if (open && lo <= b) {
        b = std::max(b, hi);
        continue;
      }
      if (open) len += b - a;
      a = lo, b = hi, open = true;
    }
    if (open) len += b - a;
    return len;
  };
  area += (x1 - ox) * covered(x1) - (x0 - ox) * covered(x0);
  return area;
}

} // namespace silo
