// Engine speed, on one thread unless OMP_NUM_THREADS says otherwise:
//  1. kernel micro-benchmarks: ns per candidate pair and per contact of the pair kernel,
//     scalar (the specification) against SIMD (the instruction set dispatched here);
//  2. the cost per particle-step of a settled bed from 10^3 to 10^6 particles (a lattice-plus-
//     jitter packing in a box of aspect 2 under gravity, scalar and SIMD).
//
//   engine_bench [--min N] [--max N] [--steps-budget PARTICLE_STEPS]
//                [--kernel both|simd|scalar] [--mixed-ids] [--pair-order auto|list|memory]
//                [--rebuild-every K] [--rows R] [--interleave ROUNDS] [--common-sizes 0|1]
// --rebuild-every K: a full rebuild of the neighbour lists every K timed steps, as a flowing
// silo rebuilds (every 20-40 steps in discharge; a bed at rest hardly ever does).
// --rows R: every bed R rows high and as wide as its size needs (a wider silo, the same
// column under gravity at every size), instead of a box of aspect about 2, whose column, and
// so its compression and the swing that follows, grows with the size.
// --interleave ROUNDS: the SIMD beds of every size built first and stepped in turn, each size a
// share of its steps per round (the order reversed every other round), so that the machine's
// swings of speed, which last seconds here, fall on every size alike; each round's ratio of the
// dearest size to the cheapest is printed. The same steps as without it, in the same order.
// --common-sizes 0: the kernels gather every radius and mass (WorldConfig::common_sizes).
//
// perf/engine_bench.sh runs it with the silo scenes; results in docs/speed.md.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "contact_kernels.hpp"
#include "pair_kernel_simd.hpp"
#include "world.hpp"

using namespace silo;

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// A hexagonal lattice compressed to a spacing of 0.9995 d with jitter of 2e-4 d (so every
// neighbour starts in contact, as in a settled bed: three contacts per particle), filling a box
// of aspect about 2 that holds n particles (or rows rows of it), with three plane walls. The stable
// ids follow the lattice (a fresh packing), or with mixed_ids are shuffled (a silo long after its
// opening: re-insertion leaves the ids unrelated to the positions, and the pairs' list, in id
// order, then gathers from anywhere in memory).
World bed(std::size_t n, bool simd, std::uint64_t seed, bool mixed_ids = false,
          WorldConfig::PairOrder order = WorldConfig::PairOrder::automatic, std::size_t rows = 0,
          bool common_sizes = true) {
  const double d = 1e-3, a = 0.9995 * d, hz = a * std::sqrt(3.0) / 2;
  const std::size_t per_row =
      rows ? std::max<std::size_t>(4, (n + rows - 1) / rows)
           : std::max<std::size_t>(4, std::size_t(std::sqrt(double(n) / 2.3)));
  const double width = (double(per_row) + 0.5) * a + 1e-4 * d;
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(-2e-4 * d, 2e-4 * d);
  std::vector<std::uint32_t> ids(n);
  for (std::size_t k = 0; k < n; ++k) ids[k] = std::uint32_t(k);
  if (mixed_ids) std::shuffle(ids.begin(), ids.end(), g);
  Particles p;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t row = k / per_row, col = k % per_row;
    const double x = 0.5 * d + double(col) * a + (row % 2 ? 0.5 * a : 0.0) + u(g);
    const double z = 0.5 * d + 1e-4 * d + double(row) * hz + u(g);
    p.add(ids[k], {x, 0.0, z}, {}, {}, 0.5 * d, sphere_mass(0.5 * d, 2500.0));
  }
  std::vector<Wall> walls = {{Wall::Kind::plane, {0, 0}, {1, 0}, {}, {}},
                             {Wall::Kind::plane, {width, 0}, {-1, 0}, {}, {}},
                             {Wall::Kind::plane, {0, 0}, {0, 1}, {}, {}}};
  WorldConfig c;
  c.pair_law = mix(Material{}, Material{});
  c.wall_law = c.pair_law;
  c.gravity = {0, -9.81};
  c.dt = 1e-5;
  c.skin = 0.1 * d;
  c.simd = simd;
  c.pair_order = order;
  c.common_sizes = common_sizes;
  return World(std::move(p), walls, c);
}

struct Pairs {
  std::vector<double> x, z, vx, vz, w, r, m, fx, fz, t, sx, sz;
  std::vector<std::uint32_t> i, j;
};

// Random pairs around touching (as the SIMD test): about two thirds in contact.
Pairs random_pairs(std::size_t pairs) {
  std::mt19937_64 g(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Pairs c;
  for (std::size_t p = 0; p < pairs; ++p) {
    for (int s = 0; s < 2; ++s) {
      c.r.push_back(0.5e-3), c.m.push_back(sphere_mass(0.5e-3, 2500.0));
      c.vx.push_back(u(g) - 0.5), c.vz.push_back(u(g) - 0.5), c.w.push_back(100 * (u(g) - 0.5));
      c.fx.push_back(0), c.fz.push_back(0), c.t.push_back(0);
    }
    const double ang = 6.283185307179586 * u(g), dist = 1e-3 * (0.95 + 0.1 * u(g));
    c.x.push_back(0.01 * double(p)), c.z.push_back(0);
    c.x.push_back(0.01 * double(p) + dist * std::cos(ang)), c.z.push_back(dist * std::sin(ang));
    c.i.push_back(std::uint32_t(2 * p)), c.j.push_back(std::uint32_t(2 * p + 1));
    c.sx.push_back(1e-7 * u(g)), c.sz.push_back(1e-7 * u(g));
  }
  // Shuffle the pair order so that the gathers are not sequential (as in a real list, roughly).
  for (std::size_t k = pairs; k > 1; --k) {
    const std::size_t o = g() % k;
    std::swap(c.i[k - 1], c.i[o]), std::swap(c.j[k - 1], c.j[o]);
  }
  return c;
}

// The beds of every size stepped in turn (--interleave).
int interleaved(std::size_t min_n, std::size_t max_n, double budget, int rounds, bool mixed_ids,
                WorldConfig::PairOrder order, std::size_t rows, std::uint64_t rebuild_every,
                bool common_sizes) {
  struct Bed {
    std::size_t n;
    std::unique_ptr<World> w;
    std::uint64_t steps, done = 0;
    double seconds = 0.0;
  };
  std::vector<Bed> beds;
  for (std::size_t n = min_n; n <= max_n; n *= 10) {
    Bed b{n,
          std::unique_ptr<World>(new World(bed(n, true, 3, mixed_ids, order, rows, common_sizes))),
          std::max<std::uint64_t>(20, std::uint64_t(budget / double(n)))};
    if (b.w->setup_forces().failed) return 1;
    for (int k = 0; k < 200; ++k) b.w->step(); // the load first, as below
    beds.push_back(std::move(b));
  }
  std::printf("\n%d rounds; ns per particle-step by size (", rounds);
  for (const auto& b : beds) std::printf("%s%zu", &b == &beds[0] ? "" : ", ", b.n);
  std::printf("), and the dearest over the cheapest\n\n");
  for (int r = 0; r < rounds; ++r) {
    std::vector<double> ns(beds.size());
    for (std::size_t q = 0; q < beds.size(); ++q) {
      Bed& b = beds[r % 2 ? beds.size() - 1 - q : q];
      const std::uint64_t until = b.steps * std::uint64_t(r + 1) / std::uint64_t(rounds);
      if (until <= b.done) continue;
      World& w = *b.w;
      const std::uint64_t first = b.done;
      auto before = [&] {
        if (b.done % 1000 == 999) w.sort_by_cells();
        if (rebuild_every && b.done % rebuild_every == rebuild_every - 1) w.force_rebuild();
      };
      const double t0 = now();
      before();
      const StepFailure f = w.steps([&] {
        if (++b.done == until) return false;
        before();
        return true;
      });
      const double s = now() - t0;
      if (f.failed) return std::printf("numerical failure at n = %zu\n", b.n), 1;
      b.seconds += s;
      ns[std::size_t(&b - &beds[0])] = 1e9 * s / (double(b.n) * double(b.done - first));
    }
    std::printf("round %d:", r + 1);
    double lo = 1e300, hi = 0.0; // of the sizes that stepped in this round (0: none)
    for (double v : ns) {
      std::printf(v > 0.0 ? " %.1f" : " -", v);
      if (v > 0.0) lo = std::min(lo, v), hi = std::max(hi, v);
    }
    std::printf("  (%.2fx)\n", hi / lo);
  }
  std::printf("\n| particles | steps | contacts per particle | ns per particle-step |\n"
              "|---|---|---|---|\n");
  double lo = 1e300, hi = 0.0;
  for (const auto& b : beds) {
    const double ns = 1e9 * b.seconds / (double(b.n) * double(b.done));
    lo = std::min(lo, ns), hi = std::max(hi, ns);
    std::printf("| %zu | %llu | %.2f | %.1f |\n", b.n, (unsigned long long)b.done,
                double(b.w->contacts()) / double(b.n), ns);
  }
  std::printf("\nthe dearest size over the cheapest, all rounds: %.2fx (+-15 %% allows 1.35x)\n",
              hi / lo);
  return 0;
}

} // namespace

int main(int argc, char** argv) {
  std::size_t min_n = 1000, max_n = 1000000;
  double budget = 3e7;
  std::string kernel = "both";
  bool mixed_ids = false;
  std::uint64_t rebuild_every = 0;
  std::size_t rows = 0;
  int interleave = 0;
  bool common_sizes = true;
  auto order = WorldConfig::PairOrder::automatic;
  for (int k = 1; k < argc; ++k) {
    const bool value = k + 1 < argc;
    if (!std::strcmp(argv[k], "--mixed-ids"))
      mixed_ids = true;
    else if (value && !std::strcmp(argv[k], "--min"))
      min_n = std::stoul(argv[++k]);
    else if (value && !std::strcmp(argv[k], "--max"))
      max_n = std::stoul(argv[++k]);
    else if (value && !std::strcmp(argv[k], "--steps-budget"))
      budget = std::stod(argv[++k]);
    else if (value && !std::strcmp(argv[k], "--rebuild-every"))
      rebuild_every = std::stoull(argv[++k]);
    else if (value && !std::strcmp(argv[k], "--rows"))
      rows = std::stoul(argv[++k]);
    else if (value && !std::strcmp(argv[k], "--interleave"))
      interleave = std::stoi(argv[++k]);
    else if (value && (!std::strcmp(argv[k + 1], "0") || !std::strcmp(argv[k + 1], "1")) &&
             !std::strcmp(argv[k], "--common-sizes"))
      common_sizes = argv[++k][0] == '1';
    else if (value && !std::strcmp(argv[k], "--pair-order") && pair_order_named(argv[k + 1], order))
      ++k;
    else if (value && !std::strcmp(argv[k], "--kernel") &&
             (!std::strcmp(argv[k + 1], "both") || !std::strcmp(argv[k + 1], "simd") ||
              !std::strcmp(argv[k + 1], "scalar")))
      kernel = argv[++k];
    else {
      std::fprintf(stderr, "engine_bench: bad argument %s (see the file's head)\n", argv[k]);
      return 2;
    }
  }
  std::printf("SIMD instruction set dispatched here: %s (%zu doubles per batch)\n\n",
              simd_arch().c_str(), simd_width());
  // 1. Kernel micro-benchmarks.
  {
    const std::size_t n = 20000; // particles and pairs in L2, as in a cell-sorted list
    Pairs c = random_pairs(n);
    const ContactLaw law = mix(Material{}, Material{});
    std::printf("| pair kernel | ns per candidate pair | ns per contact | contacts |\n"
                "|---|---|---|---|\n");
    ForceRows rows;
    for (int mode = 0; mode < 3; ++mode) { // scalar, SIMD, SIMD with the rows (as World runs it)
      double best = 1e300;
      ContactStats st;
      double* const scratch = mode == 2 ? rows.take(c.x.size(), ForceRows::width(false)) : nullptr;
      for (int rep = 0; rep < 50; ++rep) {
        Pairs w = c;
        const ParticleState s{w.x, w.z, w.vx, w.vz, w.w, w.r, w.m};
        const ParticleForces f{w.fx, w.fz, w.t};
        const PairListView l{w.i, w.j, w.sx, w.sz};
        const double t0 = now();
        st = mode == 0 ? pair_forces(law, s, l, f, 1e-5, true)
                       : pair_forces_simd(law, s, l, f, 0, n, 1e-5, true, {}, false, scratch);
        best = std::min(best, now() - t0);
      }
      const std::string name = mode == 0   ? std::string("scalar (pair_forces)")
                               : mode == 1 ? simd_arch() + " (pair_forces_simd)"
                                           : simd_arch() + " (pair_forces_simd, force rows)";
      std::printf("| %s | %.2f | %.2f | %llu of %zu |\n", name.c_str(), 1e9 * best / double(n),
                  1e9 * best / double(st.contacts), (unsigned long long)st.contacts, n);
    }
  }
  if (interleave > 0)
    return interleaved(min_n, max_n, budget, interleave, mixed_ids, order, rows, rebuild_every,
                       common_sizes);
  // 2. Cost per particle-step of a bed against its size.
  std::printf("\n| particles | kernel | steps | contacts per particle | particle-steps/s | ns per "
              "particle-step |\n|---|---|---|---|---|---|\n");
  for (std::size_t n = min_n; n <= max_n; n *= 10) {
    for (bool simd : {false, true}) {
      if (kernel != "both" && (kernel == "simd") != simd) continue;
      World w = bed(n, simd, 3, mixed_ids, order, rows, common_sizes);
      if (w.setup_forces().failed) return 1;
      // Let the lattice take its load first (contacts form under gravity), then time.
      const std::uint64_t warm = 200;
      for (std::uint64_t k = 0; k < warm; ++k) w.step();
      const std::uint64_t steps = std::max<std::uint64_t>(20, std::uint64_t(budget / double(n)));
      // Through World::steps(), as silo_run steps (its ordinary steps in one parallel region).
      std::uint64_t k = 0;
      auto before = [&] {
        if (k % 1000 == 999) w.sort_by_cells();
        if (rebuild_every && k % rebuild_every == rebuild_every - 1) w.force_rebuild();
      };
      const double t0 = now();
      before();
      const StepFailure f = w.steps([&] {
        if (++k == steps) return false;
        before();
        return true;
      });
      const double s = now() - t0;
      if (f.failed) {
        std::printf("numerical failure at n = %zu\n", n);
        return 1;
      }
      std::printf("| %zu | %s | %llu | %.2f | %.3g | %.1f |\n", n,
                  simd ? simd_arch().c_str() : "scalar", (unsigned long long)steps,
                  double(w.contacts()) / double(n), double(n) * double(steps) / s,
                  1e9 * s / (double(n) * double(steps)));
    }
  }
  return 0;
}
