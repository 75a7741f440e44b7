// Threads that share the pair forces by owner (World's shares): each owner runs, in list
// order, every pair with a particle of its own and adds forces to its own particles only.
// Against the one-pass kernel over the whole list, on a compressed cluster where every
// particle has several contacts: the same force bits for every particle, the same shear in
// every copy of a pair, every contact counted once and the same deepest overlap, for the
// scalar and the SIMD kernels (dispatched, and each instruction set's), with owners of uneven
// sizes, in the planar and the quasi-2D model.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>
#include <vector>

#include "contact_kernels.hpp"
#include "material.hpp"
#include "pair_kernel_simd.hpp"

using namespace silo;

namespace {

constexpr double zero_bits = 0.0;

struct Cluster {
  std::vector<double> x, z, vx, vz, w, r, m;
  std::vector<double> y, vy, wx, wz; // quasi-2D (empty when planar)
  std::vector<std::uint32_t> i, j;   // candidates, in a list order unrelated to memory order
  std::vector<double> sx, sz, sy;
  ParticleState state() {
    ParticleState s{x, z, vx, vz, w, r, m};
    if (!y.empty()) s.y = y, s.vy = vy, s.wx = wx, s.wz = wz;
    return s;
  }
};

// A jittered triangular lattice pressed 2 % closer than touching, its particles in shuffled
// memory order; candidates within a skin, sorted by a random "stable id" of each particle.
// Quasi-2D (spatial): the centres also up to 0.025 d off the plane, and spins about every axis.
Cluster make_cluster(std::uint64_t seed, bool spatial = false) {
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Cluster c;
  const double d = 1e-3, a = 0.98 * d;
  const std::size_t rows = 20, cols = 25, n = rows * cols;
  std::vector<std::uint32_t> slot(n);
  std::iota(slot.begin(), slot.end(), 0u);
  std::shuffle(slot.begin(), slot.end(), g); // memory index of lattice site k
  c.x.resize(n), c.z.resize(n), c.vx.resize(n), c.vz.resize(n), c.w.resize(n), c.r.resize(n),
      c.m.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t q = slot[k], row = k / cols, col = k % cols;
    c.x[q] = double(col) * a + (row % 2 ? 0.5 * a : 0.0) + 0.02 * d * (u(g) - 0.5);
    c.z[q] = double(row) * a * std::sqrt(3.0) / 2 + 0.02 * d * (u(g) - 0.5);
    c.r[q] = 0.5 * d * (0.98 + 0.04 * u(g));
    c.m[q] = sphere_mass(c.r[q], 2500.0);
    c.vx[q] = 0.2 * (u(g) - 0.5), c.vz[q] = 0.2 * (u(g) - 0.5), c.w[q] = 400 * (u(g) - 0.5);
  }
  if (spatial) {
    c.y.resize(n), c.vy.resize(n), c.wx.resize(n), c.wz.resize(n);
    for (std::size_t q = 0; q < n; ++q)
      c.y[q] = 0.05 * d * (u(g) - 0.5), c.vy[q] = 0.2 * (u(g) - 0.5), c.wx[q] = 400 * (u(g) - 0.5),
      c.wz[q] = 400 * (u(g) - 0.5);
  }
  std::vector<std::uint32_t> id(n);
  std::iota(id.begin(), id.end(), 0u);
  std::shuffle(id.begin(), id.end(), g);
  std::vector<std::uint64_t> keys;
  std::vector<std::uint32_t> of_id(n);
  for (std::uint32_t q = 0; q < n; ++q) of_id[id[q]] = q;
  for (std::uint32_t p = 0; p < n; ++p)
    for (std::uint32_t q = p + 1; q < n; ++q) {
      const double dx = c.x[p] - c.x[q], dz = c.z[p] - c.z[q], reach = c.r[p] + c.r[q] + 0.1 * d;
      const double dy = spatial ? c.y[p] - c.y[q] : 0.0;
      if (dx * dx + dy * dy + dz * dz < reach * reach)
        keys.push_back(std::uint64_t(std::min(id[p], id[q])) << 32 | std::max(id[p], id[q]));
    }
  std::sort(keys.begin(), keys.end());
  for (const std::uint64_t k : keys) {
    c.i.push_back(of_id[k >> 32]), c.j.push_back(of_id[k & 0xffffffffu]);
    const double s = u(g) < 0.3 ? 0.0 : 1e-5 * u(g);
    c.sx.push_back(s * (u(g) - 0.5)), c.sz.push_back(s * (u(g) - 0.5));
    if (spatial) c.sy.push_back(s * (u(g) - 0.5));
  }
  return c;
}

// An owner's pairs by the kernel of one instruction set (the batches, then the last pairs by
// the scalar code).
template <class Arch>
ContactStats by_arch(const ContactLaw& law, Cluster& c, const PairListView& list,
                     const ParticleForces& f, double dt, Owned own, bool dense,
                     double* rows = nullptr) {
  const std::size_t n = list.i.size(), full = n - n % (Arch::alignment() / sizeof(double));
  PairBatchArgs a{};
  a.x = c.x.data(), a.z = c.z.data(), a.vx = c.vx.data(), a.vz = c.vz.data(), a.w = c.w.data();
  a.radius = c.r.data(), a.mass = c.m.data();
  a.i = list.i.data(), a.j = list.j.data(), a.sx = list.sx.data(), a.sz = list.sz.data();
  a.fx = f.fx.data(), a.fz = f.fz.data(), a.t = f.t.data();
  if (!c.y.empty()) {
    a.y = c.y.data(), a.vy = c.vy.data(), a.wx = c.wx.data(), a.wz = c.wz.data();
    a.sy = list.sy.data(), a.fy = f.fy.data(), a.tx = f.tx.data(), a.tz = f.tz.data();
  }
  a.begin = 0, a.pairs = full, a.dt = dt, a.update_shear = true, a.dense = dense;
  a.own_begin = own.begin, a.own_span = own.end - own.begin;
  if (rows) { // the owned particles' forces set through the rows (pair_forces_simd()' way)
    const std::size_t particles = c.x.size();
    a.rows = rows, a.rows_begin = std::min<std::size_t>(own.begin, particles);
    a.rows_end = std::min<std::size_t>(own.end, particles);
  }
  ContactStats st = PairKernel{}(Arch{}, law, a);
  merge(st, pair_forces(law, c.state(), list.subrange(full, n), f, dt, true, own));
  return st;
}

} // namespace

TEST_CASE("owned ranges: each particle's pair forces bit for bit those of one pass",
          "[kernels][simd][threads]") {
  const ContactLaw law = mix(Material{}, Material{});
  const double dt = 1e-5;
  const auto avail = xsimd::available_architectures();
  for (const bool spatial : {false, true}) {
    const Cluster base = make_cluster(11, spatial);
    const std::size_t n = base.x.size();
    // The reference: one pass over the whole list.
    Cluster ref = base;
    auto forces = [&](std::vector<double>* v) {
      ParticleForces f{v[0], v[1], v[2]};
      if (spatial) f.fy = v[3], f.tx = v[4], f.tz = v[5];
      return f;
    };
    std::vector<double> rf[6]; // fx fz t fy tx tz
    for (auto& v : rf) v.assign(n, 0.0);
    const ContactStats rs =
        pair_forces(law, ref.state(), {ref.i, ref.j, ref.sx, ref.sz, ref.sy}, forces(rf), dt, true);
    REQUIRE(rs.contacts > 2 * n); // a pressed cluster: about three contacts per particle
    ForceRows scratch;
    for (const std::vector<std::uint32_t>& cuts :
         {std::vector<std::uint32_t>{0, 250, 500}, std::vector<std::uint32_t>{0, 37, 300, 500},
          std::vector<std::uint32_t>{0, 1, 499, 500}, std::vector<std::uint32_t>{0, UINT32_MAX}})
      for (int mode = 0; mode < 13; ++mode) {
        // 0 scalar; 1, 2 SIMD dispatched, the contacts gathered first or in place; 3-8 the
        // kernel of each instruction set (sse2, avx2, avx512f), gathered first or in place;
        // 9, 10 dispatched and 11, 12 avx512f with the force rows (ForceRows), which set the
        // forces (here from NaN) instead of adding to them. One owner of all (UINT32_MAX):
        // a single pass's Owned{}.
        const bool with_rows = mode > 8;
        const int arch = mode < 3 ? -1 : mode < 9 ? (mode - 3) / 2 : mode < 11 ? -1 : 2;
        const bool simd = mode > 0, dense = mode == 2 || (mode > 2 && (mode - 3) % 2 == 1);
        if ((arch == 1 && !avail.avx2) || (arch == 2 && !avail.avx512f)) {
          WARN("instruction set " << arch << " not on this machine: its kernel is not tested");
          continue;
        }
        double* const rows = with_rows ? scratch.take(n, ForceRows::width(spatial)) : nullptr;
        Cluster c = base;
        std::vector<double> g[6];
        for (auto& v : g) v.assign(n, with_rows ? std::nan("") : 0.0);
        ContactStats total;
        bool shear_same = true;
        std::size_t copies = 0;
        for (std::size_t o = 0; o + 1 < cuts.size(); ++o) {
          const Owned own{cuts[o], cuts[o + 1]};
          // This owner's pairs, in list order, with their own copy of the shear.
          std::vector<std::uint32_t> si, sj, at;
          std::vector<double> ssx, ssz, ssy;
          for (std::size_t k = 0; k < c.i.size(); ++k)
            if (own.has(c.i[k]) || own.has(c.j[k])) {
              si.push_back(c.i[k]), sj.push_back(c.j[k]), at.push_back(std::uint32_t(k)),
                  ssx.push_back(c.sx[k]), ssz.push_back(c.sz[k]);
              if (spatial) ssy.push_back(c.sy[k]);
            }
          copies += si.size();
          const PairListView list{si, sj, ssx, ssz, ssy};
          const ParticleForces f = forces(g);
          ContactStats st;
          if (arch == 0)
            st = by_arch<xsimd::sse2>(law, c, list, f, dt, own, dense);
          else if (arch == 1)
            st = by_arch<xsimd::avx2>(law, c, list, f, dt, own, dense);
          else if (arch == 2)
            st = by_arch<xsimd::avx512f>(law, c, list, f, dt, own, dense, rows);
          else
            st = simd ? pair_forces_simd(law, c.state(), list, f, 0, si.size(), dt, true, own,
                                         dense, rows)
                      : pair_forces(law, c.state(), list, f, dt, true, own);
          merge(total, st);
          for (std::size_t k = 0; k < si.size(); ++k)
            shear_same = shear_same && std::memcmp(&ssx[k], &ref.sx[at[k]], 8) == 0 &&
                         std::memcmp(&ssz[k], &ref.sz[at[k]], 8) == 0 &&
                         (!spatial || std::memcmp(&ssy[k], &ref.sy[at[k]], 8) == 0);
        }
        INFO((spatial ? "quasi-2D, " : "planar, ")
             << (simd ? (dense ? "SIMD in place" : "SIMD") : "scalar")
             << (arch == 0   ? " sse2"
                 : arch == 1 ? " avx2"
                 : arch == 2 ? " avx512f"
                             : "")
             << (with_rows ? ", force rows" : "") << ", " << cuts.size() - 1
             << " owners, first cut " << cuts[1]);
        if (cuts.size() > 2) CHECK(copies > c.i.size()); // pairs across owners ran in both
        if (with_rows)
          CHECK(std::all_of(rows, rows + ForceRows::width(spatial) * n, [](double v) {
            return std::memcmp(&v, &zero_bits, 8) == 0; // left +0 for the next pass
          }));
        for (int k = 0; k < (spatial ? 6 : 3); ++k)
          CHECK(std::memcmp(g[k].data(), rf[k].data(), n * 8) == 0);
        CHECK(shear_same);
        CHECK(total.contacts == rs.contacts);
        CHECK(total.max_overlap_ratio == rs.max_overlap_ratio);
      }
  }
}

TEST_CASE("the owned pairs' positions on every instruction set are those the pairs test finds",
          "[kernels][simd]") {
  // Random pairs of indices below 1000 (and a few at the top of the range), counts that do
  // and do not fill a batch, ranges at the start, in the middle, empty and everything.
  std::mt19937_64 g(17);
  std::uniform_int_distribution<std::uint32_t> index(0, 999);
  const auto avail = xsimd::available_architectures();
  int checked = 0;
  for (const std::size_t count : {0, 1, 7, 15, 16, 17, 33, 1000, 1003}) {
    std::vector<std::uint32_t> pi(count), pj(count);
    for (std::size_t u = 0; u < count; ++u) {
      pi[u] = index(g), pj[u] = index(g);
      if (u % 97 == 5) pj[u] = UINT32_MAX - std::uint32_t(u % 3);
    }
    const Owned ranges[] = {{0, 300}, {400, 650}, {500, 500}, {999, 1000}, {0, UINT32_MAX}};
    for (const Owned own : ranges) {
      std::vector<std::uint32_t> want;
      for (std::size_t u = 0; u < count; ++u)
        if (own.has(pi[u]) || own.has(pj[u])) want.push_back(std::uint32_t(u));
      auto check = [&](const char* name, auto run) {
        std::vector<std::uint32_t> out(count + 16, 12345);
        const OwnedArgs args{pi.data(), pj.data(), count, own.begin, own.end - own.begin,
                             out.data()};
        out.resize(run(args));
        INFO(name << ", " << count << " pairs, owned [" << own.begin << ", " << own.end << ")");
        CHECK(out == want);
        ++checked;
      };
      check("sse2", [](const OwnedArgs& a) { return OwnedKernel{}(xsimd::sse2{}, a); });
      if (avail.avx2)
        check("avx2", [](const OwnedArgs& a) { return OwnedKernel{}(xsimd::avx2{}, a); });
      if (avail.avx512f)
        check("avx512f", [](const OwnedArgs& a) { return OwnedKernel{}(xsimd::avx512f{}, a); });
      check("dispatched", [](const OwnedArgs& a) { return owned_pairs_simd(a); });
    }
  }
  CHECK(checked >= 9 * 5 * 2);
}
