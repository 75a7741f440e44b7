#include "cell_grid.hpp"

#include "pair_kernel_simd.hpp"

#include <algorithm>
#include <cmath>

namespace silo {

void CellGrid::build(std::span<const double> x, std::span<const double> z,
                     std::span<const double> radius, std::span<const std::uint32_t> id,
                     double cell_size, std::size_t max_cells) {
  const std::size_t n = x.size();
  frame(bounds(x, z, 0, n), n, cell_size, 1, max_cells);
  count(0, x, z, 0, n);
  offsets(0, cells(), 0);
  place(0, x, z, radius, id, 0, n);
}

void CellGrid::Bounds::merge(const Bounds& o) {
  if (o.empty) return;
  if (empty) {
    *this = o;
    return;
  }
  xmin = std::min(xmin, o.xmin), xmax = std::max(xmax, o.xmax);
  zmin = std::min(zmin, o.zmin), zmax = std::max(zmax, o.zmax);
}

CellGrid::Bounds CellGrid::bounds(std::span<const double> x, std::span<const double> z,
                                  std::size_t b, std::size_t e) {
  if (b >= e) return {};
  const auto [xa, xb] =
      std::minmax_element(x.begin() + std::ptrdiff_t(b), x.begin() + std::ptrdiff_t(e));
  const auto [za, zb] =
      std::minmax_element(z.begin() + std::ptrdiff_t(b), z.begin() + std::ptrdiff_t(e));
  return {*xa, *xb, *za, *zb, false};
}

void CellGrid::frame(const Bounds& all, std::size_t n, double cell_size, std::size_t parts,
                     std::size_t max_cells) {
  // (No particles: one cell at the origin. Its size is then 2 R + skin with no radius, which
  // is zero for a skin of zero, as a silo scene starts empty: any positive size frames it.)
  double cell = cell_size > 0.0 ? cell_size : 1.0;
  auto along = [&](double extent) { return std::int64_t(std::floor(extent / cell)) + 1; };
  while (double(along(all.xmax - all.xmin)) * double(along(all.zmax - all.zmin)) >
         double(max_cells))
    cell *= 2.0;
  x0_ = all.xmin;
  z0_ = all.zmin;
  inv_cell_ = 1.0 / cell;
  nx_ = along(all.xmax - all.xmin);
  nz_ = along(all.zmax - all.zmin);
  const std::size_t ncells = std::size_t(nx_ * nz_);
  parts_ = parts;
  counts_.assign(parts * ncells, 0);
  start_.resize(ncells + 1);
  start_[ncells] = std::uint32_t(n);
  cell_of_.resize(n);
  order_.resize(n);
  // (A batch of padding for the SIMD search, which reads whole batches and masks the lanes
  // past a run's end.)
  xs_.resize(n + pad), zs_.resize(n + pad), rs_.resize(n + pad), ids_.resize(n + pad);
  for (std::size_t a = n; a < n + pad; ++a) xs_[a] = zs_[a] = rs_[a] = 0.0, ids_[a] = 0;
}

void CellGrid::count(std::size_t part, std::span<const double> x, std::span<const double> z,
                     std::size_t b, std::size_t e) {
  std::uint32_t* const c = counts_.data() + part * cells();
  for (std::size_t i = b; i < e; ++i) {
    auto cx = std::min<std::int64_t>(std::int64_t((x[i] - x0_) * inv_cell_), nx_ - 1);
    auto cz = std::min<std::int64_t>(std::int64_t((z[i] - z0_) * inv_cell_), nz_ - 1);
    cell_of_[i] = std::uint32_t(cz * nx_ + cx);
    ++c[cell_of_[i]];
  }
}

std::uint32_t CellGrid::count_cells(std::size_t c0, std::size_t c1) const {
  std::uint32_t total = 0;
  for (std::size_t u = 0; u < parts_; ++u) {
    const std::uint32_t* const c = counts_.data() + u * cells();
    for (std::size_t k = c0; k < c1; ++k) total += c[k];
  }
  return total;
}

void CellGrid::offsets(std::size_t c0, std::size_t c1, std::uint32_t first) {
  // Cell by cell, and within a cell part by part: the order of one pass over the particles.
  const std::size_t ncells = cells();
  std::uint32_t at = first;
  for (std::size_t k = c0; k < c1; ++k) {
    start_[k] = at;
    for (std::size_t u = 0; u < parts_; ++u) {
      std::uint32_t& c = counts_[u * ncells + k];
      const std::uint32_t here = c;
      c = at;
      at += here;
    }
  }
}

void CellGrid::place(std::size_t part, std::span<const double> x, std::span<const double> z,
                     std::span<const double> radius, std::span<const std::uint32_t> id,
                     std::size_t b, std::size_t e) {
  std::uint32_t* const next = counts_.data() + part * cells();
  for (std::size_t i = b; i < e; ++i) {
    const std::uint32_t a = next[cell_of_[i]]++;
    order_[a] = std::uint32_t(i);
    xs_[a] = x[i], zs_[a] = z[i], rs_[a] = radius[i], ids_[a] = id[i];
  }
}

// A cell's runs of the half shell (candidate_pairs()): the rest of its own cell with the next
// one, [first, own_end), and three cells of the row above, [up_begin, up_end).
struct CellGrid::Shell {
  std::uint32_t first, last, own_end, up_begin, up_end;
  // The most keys the cell's particles can find in their runs.
  std::size_t most() const {
    return std::size_t(last - first) * (std::size_t(own_end - first) + (up_end - up_begin));
  }
};
CellGrid::Shell CellGrid::shell(std::int64_t cx, std::int64_t cz) const {
  const std::size_t c = std::size_t(cz * nx_ + cx);
  const bool right = cx + 1 < nx_, up = cz + 1 < nz_;
  const std::size_t o = c + std::size_t(nx_); // the cell above
  return {start_[c], start_[c + 1], start_[c + (right ? 2 : 1)],
          up ? start_[o - (cx > 0 ? 1 : 0)] : 0, up ? start_[o + (right ? 2 : 1)] : 0};
}

CandidateArgs CellGrid::candidate_args(double skin, std::int64_t row_begin, std::int64_t row_end,
                                       std::vector<std::uint32_t>& shells,
                                       std::size_t& room) const {
  shells.resize(5 * std::size_t(std::max<std::int64_t>(0, row_end - row_begin) * nx_));
  std::size_t cells = 0;
  room = 0;
  for (std::int64_t cz = row_begin; cz < row_end; ++cz)
    for (std::int64_t cx = 0; cx < nx_; ++cx) {
      const Shell h = shell(cx, cz);
      std::uint32_t* out = shells.data() + 5 * cells;
      out[0] = h.first, out[1] = h.last, out[2] = h.own_end, out[3] = h.up_begin;
      out[4] = h.up_end;
      cells += h.first != h.last; // (an empty cell's entry is written over)
      room += h.most();
    }
  shells.resize(5 * cells);
  return {xs_.data(), zs_.data(), rs_.data(), ids_.data(), shells.data(), cells, skin, nullptr};
}

void CellGrid::candidate_pairs_simd(double skin, std::vector<std::uint64_t>& keys,
                                    std::int64_t row_begin, std::int64_t row_end) const {
  std::vector<std::uint32_t> shells; // (a band's cells: a few kB)
  std::size_t room = 0;
  CandidateArgs a = candidate_args(skin, row_begin, row_end, shells, room);
  const std::size_t used = keys.size();
  keys.resize(used + room + pad);
  a.out = keys.data() + used;
  keys.resize(used + candidates_simd(a));
}

void CellGrid::candidate_pairs(double skin, std::vector<std::uint64_t>& keys) const {
  candidate_pairs(skin, keys, 0, nz_);
}

void CellGrid::candidate_pairs(double skin, std::vector<std::uint64_t>& keys,
                               std::int64_t row_begin, std::int64_t row_end) const {
  // Half-shell scan: a cell looks at itself (j after i) and at four of its eight neighbours,
  // (x+1, z), (x-1, z+1), (x, z+1), (x+1, z+1), so every pair is found once. In cell order
  // these are two runs: the rest of its own cell with the next one, and three cells of the
  // row above. The keys are written without a branch into room made beforehand.
  std::size_t used = keys.size();
  for (std::int64_t cz = row_begin; cz < row_end; ++cz) {
    for (std::int64_t cx = 0; cx < nx_; ++cx) {
      const Shell h = shell(cx, cz);
      const auto [first, last, own_end, up_begin, up_end] = h;
      if (first == last) continue;
      if (keys.size() < used + h.most()) keys.resize(std::max(2 * keys.size(), used + h.most()));
      std::uint64_t* out = keys.data();
      for (std::uint32_t a = first; a < last; ++a) {
        const double xi = xs_[a], zi = zs_[a], ri = rs_[a];
        const std::uint32_t idi = ids_[a];
        auto run = [&](std::uint32_t b0, std::uint32_t b1) {
          for (std::uint32_t b = b0; b < b1; ++b) {
            out[used] = pair_key(idi, ids_[b]);
            used += candidate(xi - xs_[b], zi - zs_[b], ri, rs_[b], skin);
          }
        };
        run(a + 1, own_end);
        run(up_begin, up_end);
      }
    }
  }
  keys.resize(used);
}

} // namespace silo
