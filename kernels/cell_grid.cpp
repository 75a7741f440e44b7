#include "cell_grid.hpp"

#include <algorithm>
#include <cmath>

namespace silo {

void CellGrid::build(std::span<const double> x, std::span<const double> z, double cell_size,
                     std::size_t max_cells) {
  const std::size_t n = x.size();
  double xmin = 0.0, xmax = 0.0, zmin = 0.0, zmax = 0.0;
  if (n > 0) {
    auto [a, b] = std::minmax_element(x.begin(), x.end());
    auto [c, d] = std::minmax_element(z.begin(), z.end());
    xmin = *a, xmax = *b, zmin = *c, zmax = *d;
  }
  double cell = cell_size;
  auto count = [&](double extent) { return std::int64_t(std::floor(extent / cell)) + 1; };
  while (double(count(xmax - xmin)) * double(count(zmax - zmin)) > double(max_cells)) cell *= 2.0;
  x0_ = xmin;
  z0_ = zmin;
  inv_cell_ = 1.0 / cell;
  nx_ = count(xmax - xmin);
  nz_ = count(zmax - zmin);
  const std::size_t ncells = std::size_t(nx_ * nz_);
  start_.assign(ncells + 1, 0);
  cell_of_.resize(n);
  order_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    auto cx = std::min<std::int64_t>(std::int64_t((x[i] - x0_) * inv_cell_), nx_ - 1);
    auto cz = std::min<std::int64_t>(std::int64_t((z[i] - z0_) * inv_cell_), nz_ - 1);
    cell_of_[i] = std::uint32_t(cz * nx_ + cx);
    ++start_[cell_of_[i] + 1];
  }
  for (std::size_t c = 0; c < ncells; ++c) start_[c + 1] += start_[c];
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) order_[fill[cell_of_[i]]++] = std::uint32_t(i);
}

void CellGrid::candidate_pairs(std::span<const double> x, std::span<const double> z,
                               std::span<const double> radius, std::span<const std::uint32_t> id,
                               double skin, std::vector<std::uint64_t>& keys) const {
  candidate_pairs(x, z, radius, id, skin, keys, 0, nz_);
}

void CellGrid::candidate_pairs(std::span<const double> x, std::span<const double> z,
                               std::span<const double> radius, std::span<const std::uint32_t> id,
                               double skin, std::vector<std::uint64_t>& keys,
                               std::int64_t row_begin, std::int64_t row_end) const {
  // Half-shell scan: a cell looks at itself (j after i) and at four of its eight neighbours,
  // so every pair is found once.
  static constexpr int shell[4][2] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};
  for (std::int64_t cz = row_begin; cz < row_end; ++cz) {
    for (std::int64_t cx = 0; cx < nx_; ++cx) {
      const std::size_t c = std::size_t(cz * nx_ + cx);
      for (std::uint32_t a = start_[c]; a < start_[c + 1]; ++a) {
        const std::uint32_t i = order_[a];
        auto test = [&](std::uint32_t j) {
          const double dx = x[i] - x[j], dz = z[i] - z[j];
          const double cut = radius[i] + radius[j] + skin;
          if (dx * dx + dz * dz < cut * cut) keys.push_back(pair_key(id[i], id[j]));
        };
        for (std::uint32_t b = a + 1; b < start_[c + 1]; ++b) test(order_[b]);
        for (const auto& s : shell) {
          const std::int64_t ox = cx + s[0], oz = cz + s[1];
          if (ox < 0 || ox >= nx_ || oz >= nz_) continue;
          const std::size_t o = std::size_t(oz * nx_ + ox);
          for (std::uint32_t b = start_[o]; b < start_[o + 1]; ++b) test(order_[b]);
        }
      }
    }
  }
}

} // namespace silo
