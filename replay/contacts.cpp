#include "contacts.hpp"

#include <algorithm>
#include <stdexcept>

namespace silo {

void ContactFinder::find(const Frame& f, const std::vector<double>& radius_by_id,
                         std::vector<std::uint64_t>& keys, bool projected) {
  const std::size_t n = f.size();
  // A quasi-2D frame carries y for every particle; a planar one none.
  const bool spatial = !f.y.empty();
  if (spatial && f.y.size() != n) throw std::runtime_error("frame y has the wrong length");
  r_.resize(n);
  keys.clear(), lo_.clear(), hi_.clear(), raw_lo_.clear(), raw_hi_.clear();
  proj_a_.clear(), proj_b_.clear();
  double rmax = 0.0, x0 = 0, x1 = 0, z0 = 0, z1 = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (k && f.id[k] <= f.id[k - 1]) throw std::runtime_error("frame ids are not ascending");
    r_[k] = f.id[k] < radius_by_id.size() ? radius_by_id[f.id[k]] : 0.0;
    rmax = std::max(rmax, r_[k]);
    x0 = k ? std::min(x0, f.x[k]) : f.x[k], x1 = k ? std::max(x1, f.x[k]) : f.x[k];
    z0 = k ? std::min(z0, f.z[k]) : f.z[k], z1 = k ? std::max(z1, f.z[k]) : f.z[k];
  }
  if (n < 2 || rmax <= 0) return;
  // Cells of side >= 2 R_max, doubled while the grid would exceed 4 cells per particle (a
  // spread-out frame).
  double cell = 2 * rmax;
  auto count = [&](double extent) { return std::size_t(extent / cell) + 1; };
  while (double(count(x1 - x0)) * double(count(z1 - z0)) > 4.0 * double(n) + 64) cell *= 2;
  const std::size_t nx = count(x1 - x0), nz = count(z1 - z0);
  const double inv = 1.0 / cell;
  start_.assign(nx * nz + 1, 0);
  cell_.resize(n);
  order_.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t cx = std::min(nx - 1, std::size_t((f.x[k] - x0) * inv));
    const std::size_t cz = std::min(nz - 1, std::size_t((f.z[k] - z0) * inv));
    cell_[k] = std::uint32_t(cz * nx + cx);
    ++start_[cell_[k] + 1];
  }
  for (std::size_t c = 0; c < nx * nz; ++c) start_[c + 1] += start_[c];
  fill_.assign(start_.begin(), start_.end() - 1);
  for (std::size_t k = 0; k < n; ++k) order_[fill_[cell_[k]]++] = std::uint32_t(k);
  // Half shell: a cell against itself (later entries) and four of its neighbours.
  const double* x = f.x.data();
  const double* z = f.z.data();
  const double* r = r_.data();
  auto scan = [&](auto test) {
    static constexpr long shell[4][2] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};
    for (std::size_t cz = 0; cz < nz; ++cz)
      for (std::size_t cx = 0; cx < nx; ++cx) {
        const std::size_t c = cz * nx + cx;
        const std::uint32_t b0 = start_[c], b1 = start_[c + 1];
        if (b0 == b1) continue;
        for (std::uint32_t a = b0; a < b1; ++a)
          for (std::uint32_t b = a + 1; b < b1; ++b) test(order_[a], order_[b]);
        for (const auto& s : shell) {
          const long ox = long(cx) + s[0], oz = long(cz) + s[1];
          if (ox < 0 || ox >= long(nx) || oz >= long(nz)) continue;
          const std::size_t o = std::size_t(oz) * nx + std::size_t(ox);
          for (std::uint32_t a = b0; a < b1; ++a)
            for (std::uint32_t b = start_[o]; b < start_[o + 1]; ++b) test(order_[a], order_[b]);
        }
      }
  };
  auto keep = [&](std::uint32_t i, std::uint32_t j) {
    raw_lo_.push_back(std::min(i, j));
    raw_hi_.push_back(std::max(i, j));
  };
  if (!spatial) {
    scan([&](std::uint32_t i, std::uint32_t j) {
      if (in_contact(x[i] - x[j], z[i] - z[j], r[i] + r[j])) keep(i, j);
    });
  } else {
    // The 3-D test (the engine's single definition) on the x-z grid's candidates.
    const double* y = f.y.data();
    if (projected)
      scan([&](std::uint32_t i, std::uint32_t j) {
        const double dx = x[i] - x[j], dz = z[i] - z[j], rs = r[i] + r[j];
        if (dx * dx + dz * dz < rs * rs) proj_a_.push_back(i), proj_b_.push_back(j);
        if (in_contact(dx, y[i] - y[j], dz, rs)) keep(i, j);
      });
    else
      scan([&](std::uint32_t i, std::uint32_t j) {
        if (in_contact(x[i] - x[j], y[i] - y[j], z[i] - z[j], r[i] + r[j])) keep(i, j);
      });
  }
  // Counting sort by the lower particle, then the few partners of each by the higher one.
  const std::size_t m = raw_lo_.size();
  bucket_.assign(n + 1, 0);
  for (auto i : raw_lo_) ++bucket_[i + 1];
  for (std::size_t i = 0; i < n; ++i) bucket_[i + 1] += bucket_[i];
  lo_.resize(m), hi_.resize(m), keys.resize(m);
  fill_.assign(bucket_.begin(), bucket_.end() - 1);
  for (std::size_t k = 0; k < m; ++k) {
    const std::uint32_t p = fill_[raw_lo_[k]]++;
    lo_[p] = raw_lo_[k], hi_[p] = raw_hi_[k];
  }
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t a = bucket_[i] + 1; a < bucket_[i + 1]; ++a)
      for (std::uint32_t b = a; b > bucket_[i] && hi_[b - 1] > hi_[b]; --b)
        std::swap(hi_[b - 1], hi_[b]);
  for (std::size_t k = 0; k < m; ++k) keys[k] = pair_key(f.id[lo_[k]], f.id[hi_[k]]);
}

} // namespace silo
