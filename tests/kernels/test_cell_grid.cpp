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
