// The candidate search against the pairs tested one by one: every pair whose centre distance
// is below R_i + R_j + skin, found once, and no other, whatever the grid's shape (one column,
// one row, cells enlarged to fit max_cells) and however the rows are split into bands.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include "cell_grid.hpp"
#include "pair_kernel_simd.hpp"

using namespace silo;

namespace {

struct Cloud {
  std::vector<double> x, z, r;
  std::vector<std::uint32_t> id;
};

// n particles, radii 0.5 d (1 +- poly), in a w x h box (d = 1): half uniform, half in tight
// clusters (overlapping, several per cell), so that cells are empty, single and crowded.
Cloud make_cloud(std::size_t n, double w, double h, double poly, std::uint64_t seed) {
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Cloud c;
  for (std::size_t k = 0; k < n; ++k) {
    double x = w * u(g), z = h * u(g);
    if (k % 2 == 1 && k > 1) { // near an earlier particle
      const std::size_t m = std::size_t(u(g) * double(k - 1));
      x = std::clamp(c.x[m] + 1.5 * (u(g) - 0.5), 0.0, w);
      z = std::clamp(c.z[m] + 1.5 * (u(g) - 0.5), 0.0, h);
    }
    c.x.push_back(x), c.z.push_back(z), c.r.push_back(0.5 * (1.0 + poly * (2 * u(g) - 1)));
    c.id.push_back(std::uint32_t((k * 7919) % n)); // stable ids not in memory order
  }
  // Two equal spheres exactly one diameter apart: not candidates without a skin (strictly
  // below the reach).
  const bool across = w >= h; // along the box's longer side
  c.x[0] = 0.25 * w, c.z[0] = 0.25 * h;
  c.x[1] = c.x[0] + (across ? 1.0 : 0.0), c.z[1] = c.z[0] + (across ? 0.0 : 1.0);
  c.r[0] = c.r[1] = 0.5;
  return c;
}

std::vector<std::uint64_t> brute_force(const Cloud& c, double skin) {
  std::vector<std::uint64_t> keys;
  for (std::size_t i = 0; i < c.x.size(); ++i)
    for (std::size_t j = i + 1; j < c.x.size(); ++j) {
      const double dx = c.x[i] - c.x[j], dz = c.z[i] - c.z[j];
      const double cut = c.r[i] + c.r[j] + skin;
      if (dx * dx + dz * dz < cut * cut) keys.push_back(pair_key(c.id[i], c.id[j]));
    }
  std::sort(keys.begin(), keys.end());
  return keys;
}

} // namespace

TEST_CASE("the candidate search finds exactly the pairs within reach", "[kernels][neighbour]") {
  struct Shape {
    double w, h;
    std::size_t n, max_cells;
  };
  const Shape shapes[] = {{30.0, 20.0, 600, std::size_t(1) << 22},
                          {1.0, 40.0, 120, std::size_t(1) << 22}, // one column
                          {40.0, 1.0, 120, std::size_t(1) << 22}, // one row
                          {30.0, 20.0, 600, 16}};                 // cells enlarged
  int checked = 0;
  for (const Shape& sh : shapes)
    for (const double poly : {0.0, 0.2})
      for (const double skin : {0.0, 0.1, 0.4}) {
        const Cloud c = make_cloud(sh.n, sh.w, sh.h, poly, 11 + checked);
        const std::vector<std::uint64_t> want = brute_force(c, skin);
        CellGrid grid;
        grid.build(c.x, c.z, c.r, c.id, 2.0 * 0.5 * (1.0 + poly) + skin, sh.max_cells);
        INFO(sh.w << " x " << sh.h << ", poly " << poly << ", skin " << skin);
        std::vector<std::uint64_t> got;
        grid.candidate_pairs(skin, got);
        std::sort(got.begin(), got.end());
        CHECK(got == want);
        // By bands of 3 rows, appended to one vector (as the keys of a band may start after
        // others).
        std::vector<std::uint64_t> banded{42}; // a key already there stays first
        for (std::int64_t b = 0; b < grid.rows(); b += 3)
          grid.candidate_pairs(skin, banded, b, std::min(grid.rows(), b + 3));
        REQUIRE(!banded.empty());
        CHECK(banded.front() == 42);
        banded.erase(banded.begin());
        std::sort(banded.begin(), banded.end());
        CHECK(banded == want);
        ++checked;
      }
  CHECK(checked == 24);
}

TEST_CASE("the SIMD candidate search gives the scalar search's keys in its order",
          "[kernels][neighbour][simd]") {
  const auto avail = xsimd::available_architectures();
  int checked = 0;
  for (const bool large_ids : {false, true})
    for (const double poly : {0.0, 0.2})
      for (const double skin : {0.0, 0.1, 0.4}) {
        Cloud c = make_cloud(700, 30.0, 20.0, poly, 40 + checked);
        if (large_ids) // half the ids past 2^31, so that the lanes' comparisons must be unsigned
          for (std::size_t k = 1; k < c.id.size(); k += 2) c.id[k] |= 0x80000000u;
        CellGrid grid;
        grid.build(c.x, c.z, c.r, c.id, 2.0 * 0.5 * (1.0 + poly) + skin);
        INFO("poly " << poly << ", skin " << skin << (large_ids ? ", large ids" : ""));
        // Whole, and by bands of 3 rows (each band's keys after the others').
        for (const std::int64_t band : {grid.rows(), std::int64_t(3)}) {
          std::vector<std::uint64_t> want;
          for (std::int64_t b = 0; b < grid.rows(); b += band)
            grid.candidate_pairs(skin, want, b, std::min(grid.rows(), b + band));
          REQUIRE(want.size() > 100);
          auto check = [&](const char* name, auto search) {
            std::vector<std::uint64_t> got;
            for (std::int64_t b = 0; b < grid.rows(); b += band)
              search(got, b, std::min(grid.rows(), b + band));
            INFO(name << ", bands of " << band << " rows");
            CHECK(got == want);
            ++checked;
          };
          auto arch = [&](auto a, const char* name) {
            check(name, [&](std::vector<std::uint64_t>& keys, std::int64_t b0, std::int64_t b1) {
              std::vector<std::uint32_t> shells;
              std::size_t room = 0;
              CandidateArgs args = grid.candidate_args(skin, b0, b1, shells, room);
              const std::size_t used = keys.size();
              keys.resize(used + room + 8);
              args.out = keys.data() + used;
              keys.resize(used + CandidateKernel{}(decltype(a){}, args));
            });
          };
          arch(xsimd::sse2{}, "sse2");
          if (avail.avx2) arch(xsimd::avx2{}, "avx2");
          if (avail.avx512f) arch(xsimd::avx512f{}, "avx512f");
          check("dispatched",
                [&](std::vector<std::uint64_t>& keys, std::int64_t b0, std::int64_t b1) {
                  grid.candidate_pairs_simd(skin, keys, b0, b1);
                });
        }
      }
  CHECK(checked >= 2 * 2 * 3 * 2 * 2);
}

TEST_CASE("a grid built in parts is the grid that build() makes", "[kernels][neighbour]") {
  // The parts' calls made in reverse order (threads run them in any order), in uneven ranges,
  // some empty (more parts than particles); the cell order and the keys, in their order.
  int checked = 0;
  for (const std::size_t n : {std::size_t(5), std::size_t(600)})
    for (const std::size_t max_cells : {std::size_t(1) << 22, std::size_t(16)})
      for (const std::size_t parts : {2, 3, 7}) {
        const Cloud c = make_cloud(n, 30.0, 20.0, 0.2, 70 + checked);
        const double skin = 0.1, cell = 2.0 * 0.6 + skin;
        CellGrid whole, in_parts;
        whole.build(c.x, c.z, c.r, c.id, cell, max_cells);
        auto split = [&](std::size_t total, std::size_t u) { // uneven: the first part the largest
          return u == 0 ? std::size_t(0) : std::min(total, total / 2 + (total / 2) * u / parts);
        };
        std::vector<std::size_t> at(parts + 1);
        for (std::size_t u = 0; u <= parts; ++u) at[u] = u == parts ? n : split(n, u);
        CellGrid::Bounds all;
        for (std::size_t u = parts; u-- > 0;)
          all.merge(CellGrid::bounds(c.x, c.z, at[u], at[u + 1]));
        in_parts.frame(all, n, cell, parts, max_cells);
        for (std::size_t u = parts; u-- > 0;) in_parts.count(u, c.x, c.z, at[u], at[u + 1]);
        const std::size_t cells = in_parts.cells();
        std::vector<std::uint32_t> first(parts + 1, 0);
        for (std::size_t u = 0; u < parts; ++u)
          first[u + 1] =
              first[u] +
              in_parts.count_cells(split(cells, u), u + 1 == parts ? cells : split(cells, u + 1));
        for (std::size_t u = parts; u-- > 0;)
          in_parts.offsets(split(cells, u), u + 1 == parts ? cells : split(cells, u + 1), first[u]);
        for (std::size_t u = parts; u-- > 0;)
          in_parts.place(u, c.x, c.z, c.r, c.id, at[u], at[u + 1]);
        INFO(n << " particles, " << parts << " parts, max_cells " << max_cells);
        REQUIRE(in_parts.rows() == whole.rows());
        CHECK(std::vector<std::uint32_t>(in_parts.cell_order().begin(),
                                         in_parts.cell_order().end()) ==
              std::vector<std::uint32_t>(whole.cell_order().begin(), whole.cell_order().end()));
        std::vector<std::uint64_t> want, got;
        whole.candidate_pairs(skin, want);
        in_parts.candidate_pairs(skin, got);
        CHECK(got == want);
        std::vector<std::uint64_t> simd;
        in_parts.candidate_pairs_simd(skin, simd, 0, in_parts.rows());
        CHECK(simd == want);
        CHECK(got.size() == brute_force(c, skin).size());
        if (n > 100) CHECK(want.size() > 100);
        ++checked;
      }
  CHECK(checked == 12);
}
