// Deterministic threads: a bed of 20000 particles (several chunks of pairs and particles, so
// that every parallel loop is split) stepped on 1, 2 and 3 threads, and with the scalar
// kernel, gives the same bits: positions, velocities, spins, forces and shear; and so do the
// pairs run in the list's order and in memory order (WorldConfig::pair_order).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "world.hpp"

#include "wall_geometry.hpp"

using namespace silo;

namespace {

// A loaded bed; spatial: the quasi-2D model, centres spread across a box 1.1 d deep with
// in-plane spin axes and out-of-plane velocities, front and back walls. one: every particle of
// diameter d (the kernels then take the common radius and mass as constants), else diameters
// that differ by up to 2e-5.
using Order = WorldConfig::PairOrder;

World bed(bool simd, bool spatial, std::size_t n = 20000, Order order = Order::automatic,
          bool one = false, std::uint64_t lasting = WorldConfig{}.memory_order_lasting,
          bool force_rows = true) {
  const double d = 1e-3, a = 0.9995 * d, hz = a * std::sqrt(3.0) / 2;
  const std::size_t per_row = 100;
  std::mt19937_64 g(5);
  std::uniform_real_distribution<double> u(-2e-4 * d, 2e-4 * d);
  Particles p;
  p.spatial = spatial;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t row = k / per_row, col = k % per_row;
    const double r = 0.5 * d * (1 + (one ? 0.0 : 0.1 * u(g) / d));
    const double x = 0.5 * d + double(col) * a + (row % 2 ? 0.5 * a : 0.0) + u(g);
    const double z = 0.5 * d + 1e-4 * d + double(row) * hz + u(g);
    const double vx = 0.01 * u(g) / d;
    Vec3 pos{x, 0.0, z}, vel{vx, 0.0, 0.0}, spin{};
    if (spatial) {
      pos.y = 100.0 * u(g); // within +-0.02 d of the mid-plane: sphere pairs off the plane
      vel.y = 0.01 * u(g) / d;
      spin = {500.0 * u(g) / d, 0.0, 500.0 * u(g) / d};
    }
    p.add(std::uint32_t((k * 7919) % n), pos, vel, spin, r,
          sphere_mass(r, 2500.0)); // ids not in memory order
  }
  const double width = (double(per_row) + 0.5) * a + 1e-4 * d;
  std::vector<Wall> walls = {{Wall::Kind::plane, {0, 0}, {1, 0}, {}, {}},
                             {Wall::Kind::plane, {width, 0}, {-1, 0}, {}, {}},
                             {Wall::Kind::segment, {}, {}, {0, 0}, {0.4 * width, 0}},
                             {Wall::Kind::segment, {}, {}, {0.6 * width, 0}, {width, 0}}};
  if (spatial) walls.push_back(front_wall(1.1 * d)), walls.push_back(back_wall(1.1 * d));
  WorldConfig c;
  c.pair_law = mix(Material{}, Material{});
  c.wall_law = c.pair_law;
  c.gravity = {0, -9.81};
  c.dt = 1e-5;
  c.skin = 0.1 * d;
  c.simd = simd;
  c.pair_order = order;
  c.memory_order_lasting = lasting;
  c.force_rows = force_rows;
  return World(std::move(p), walls, c);
}

std::vector<double> bits(const World& w, bool spatial) {
  std::vector<double> out;
  const auto& p = w.particles();
  std::vector<std::size_t> by_id(p.size());
  for (std::size_t k = 0; k < p.size(); ++k) by_id[p.id[k]] = k;
  for (std::size_t id = 0; id < p.size(); ++id) {
    const std::size_t k = by_id[id];
    for (const auto* v : {&p.x, &p.z, &p.vx, &p.vz, &p.w, &p.fx, &p.fz, &p.t})
      out.push_back((*v)[k]);
    if (spatial)
      for (const auto* v : {&p.y, &p.vy, &p.wx, &p.wz, &p.fy, &p.tx, &p.tz}) out.push_back((*v)[k]);
  }
  out.push_back(w.external_work()); // the placements' energies (their contacts' springs)
  out.push_back(double(w.contacts()));
  return out;
}

void use_threads(int threads) {
#ifdef _OPENMP
  omp_set_num_threads(threads);
#else
  (void)threads;
#endif
}

// Steps 0 .. n - 1, each with before(s) ahead of it and after(s) behind it: a loop of step()s,
// or (through_steps) World::steps() with both in its between().
template <class Before, class After>
void run_steps(World& w, int n, bool through_steps, Before before, After after) {
  if (!through_steps) {
    for (int s = 0; s < n; ++s) {
      before(s);
      const StepFailure f = w.step();
      INFO(f.what);
      REQUIRE_FALSE(f.failed);
      after(s);
    }
    return;
  }
  int s = 0;
  before(0);
  const StepFailure f = w.steps([&] {
    after(s);
    if (++s == n) return false;
    before(s);
    return true;
  });
  INFO(f.what);
  REQUIRE_FALSE(f.failed);
  REQUIRE(s == n);
}

// read_each_step: the state read after every step (World::particles(), which makes the step's
// last kick there), instead of that kick going with the next step's first pass.
// through_steps: stepped by World::steps() (run_steps()). one: bed()'s.
std::vector<double> state_after(int threads, bool simd, bool spatial = false,
                                Order order = Order::automatic, bool read_each_step = false,
                                bool through_steps = false, bool one = false) {
  use_threads(threads);
  World w = bed(simd, spatial, 20000, order, one);
  REQUIRE_FALSE(w.setup_forces().failed);
  run_steps(
      w, 300, through_steps,
      [&](int s) {
        if (s == 150) w.sort_by_cells();
      },
      [&](int) {
        if (read_each_step) (void)w.particles();
      });
  return bits(w, spatial);
}

// A bed from which particles are taken and placed above it every 10 steps (as re-insertions
// are), some just above the highest particle, falling onto it; rebuild: a full rebuild after
// every placement, instead of the list's update. sizes: the candidate list's size after each
// step. through_steps: stepped by World::steps() (run_steps()). readings: the kinetic energy
// and the highest touching particle's height after each step.
std::vector<double> placed_after(int threads, bool rebuild, bool spatial,
                                 std::vector<std::size_t>* sizes = nullptr,
                                 Order order = Order::automatic, int* kept = nullptr,
                                 bool through_steps = false,
                                 std::vector<double>* readings = nullptr) {
  use_threads(threads);
  const double d = 1e-3;
  World w = bed(true, spatial, 3000, order);
  REQUIRE_FALSE(w.setup_forces().failed);
  bool far = false;
  std::size_t before = 0; // the list's size right after a far placement
  auto place = [&](int s) {
    if (s % 10 == 0 && s < 250) {
      for (std::uint32_t k = 0; k < 3; ++k) {
        const auto& p = w.particles();
        // The highest of the bed (never placed) in this round's band of x, where nothing was
        // placed before; the highest of all.
        const double band = 20 * d + 2.5 * d * double(s / 10);
        std::size_t high = p.size(), top = 0;
        for (std::size_t i = 0; i < p.size(); ++i) {
          if (p.id[i] >= 100 && p.x[i] >= band && p.x[i] < band + 1.5 * d &&
              (high == p.size() || p.z[i] > p.z[high]))
            high = i;
          if (p.z[i] > p.z[top]) top = i;
        }
        REQUIRE(high < p.size());
        const std::uint32_t id = std::uint32_t(s / 10 * 3) + k;
        // The first one just off the left wall, moving into it; the second right above the
        // bed's highest particle, touching it within a few steps (before it has moved half the
        // skin, which would rebuild the list).
        const double x = k == 0 ? 0.52 * d : k == 1 ? p.x[high] : 88 * d + 0.3 * d * s / 10;
        auto clearance = [&](double z) { // to the closest centre
          double c = INFINITY;
          for (std::size_t i = 0; i < p.size(); ++i)
            if (p.id[i] != id) c = std::min(c, std::hypot(p.x[i] - x, p.z[i] - z));
          return c;
        };
        double z = k == 1 ? p.z[high] + 1.02 * d : p.z[top] + 1.05 * d;
        while (clearance(z) < 1.02 * d) z += 0.005 * d;
        w.place(w.index_of(id), {x, 0.0, z}, {k == 0 ? -0.3 : 0.0, 0.0, -0.5},
                {0.0, spatial ? 30.0 : 0.0, 50.0});
      }
      if (s == 120) w.sort_by_cells();
      if (rebuild) w.force_rebuild();
    }
    far = s % 10 == 5 && s < 250;
    before = 0;
    if (far) {
      // One more, at rest and 2 d clear of every centre above the bed: no partner within reach
      // (the update keeps the list, its old pairs apart until the next rebuild).
      const auto& p = w.particles();
      const std::uint32_t id = 75 + std::uint32_t(s / 10); // 75 .. 99: not placed above
      std::size_t top = 0;
      for (std::size_t i = 0; i < p.size(); ++i)
        if (p.z[i] > p.z[top]) top = i;
      const double x = 10 * d + 3 * d * double(s / 10);
      double z = p.z[top] + 3 * d;
      auto clear = [&](double zz) {
        for (std::size_t i = 0; i < p.size(); ++i)
          if (p.id[i] != id && std::hypot(p.x[i] - x, p.z[i] - zz) < 2 * d) return false;
        return true;
      };
      while (!clear(z)) z += 0.1 * d;
      w.place(w.index_of(id), {x, 0.0, z}, {}, {});
      if (rebuild) w.force_rebuild();
      before = w.pairs().size();
    }
  };
  run_steps(w, 300, through_steps, place, [&](int) {
    if (sizes) sizes->push_back(w.pairs().size());
    if (kept && far) *kept += w.pairs().size() == before;
    if (readings)
      readings->push_back(w.kinetic_energy()), readings->push_back(w.highest_touching());
  });
  return bits(w, spatial);
}

// A one-size bed onto which four particles are added as the fill adds them (add_particle()),
// falling onto it; other_size: the second of them of diameter 1.2 d, so that the sizes stop
// being common. The state after 300 steps on two threads; touched: whether each added particle
// was slowed by a contact.
std::vector<double> added_after(bool simd, bool spatial, bool other_size,
                                std::vector<bool>* touched = nullptr, int threads = 2) {
  use_threads(threads);
  const double d = 1e-3;
  World w = bed(simd, spatial, 3000, Order::automatic, true);
  REQUIRE_FALSE(w.setup_forces().failed);
  double top = 0.0;
  for (const double z : w.particles().z) top = std::max(top, z);
  for (std::uint32_t k = 0; k < 4; ++k) {
    const double r = other_size && k == 1 ? 0.6 * d : 0.5 * d;
    w.add_particle(3000 + k, {(10.0 + 20.0 * k) * d, 0.0, top + 0.5 * d + r + 0.02 * d},
                   {0.0, 0.0, -0.5}, {0.0, spatial ? 20.0 : 0.0, 30.0}, r, sphere_mass(r, 2500.0));
  }
  for (int s = 0; s < 300; ++s) {
    const StepFailure f = w.step();
    INFO(f.what);
    REQUIRE_FALSE(f.failed);
  }
  if (touched) {
    const auto& p = w.particles();
    for (std::uint32_t k = 0; k < 4; ++k) // free fall would have reached -0.53 m/s
      touched->push_back(p.vz[w.index_of(3000 + k)] > -0.52);
  }
  return bits(w, spatial);
}

} // namespace

TEST_CASE("1, 2 and 3 threads and the scalar kernel give the same bits", "[engine][threads]") {
  const auto one = state_after(1, true);
  CHECK(one.back() > 30000); // contacts: a loaded bed
  for (int threads : {2, 3}) {
    const auto many = state_after(threads, true);
    INFO(threads << " threads");
    CHECK(std::memcmp(one.data(), many.data(), one.size() * sizeof(double)) == 0);
  }
  const auto scalar = state_after(2, false);
  CHECK(std::memcmp(one.data(), scalar.data(), one.size() * sizeof(double)) == 0);
#ifdef _OPENMP
  omp_set_num_threads(omp_get_num_procs());
#endif
}

TEST_CASE("the SIMD pass without the force rows gives their bits and the scalar kernel's, on "
          "1-3 threads",
          "[engine][threads]") {
  // WorldConfig::force_rows = false: the SIMD pass adds to the force arrays, which World
  // zeroes first (the path of AVX2 and SSE2, which have no rows form, and of a user who turns
  // them off); on AVX-512 the default takes the rows. Small beds (3000 particles, past the
  // size that threads share), in the list's order and in memory order, with a sort at step 60.
  // 94-97 % of their candidates touch, so after the first pass (on the contacts only) the law
  // runs in place; the owners' test (tests/kernels/test_owned.cpp) takes both forms apart.
  for (const bool spatial : {false, true})
    for (const Order order : {Order::list, Order::memory}) {
      INFO((spatial ? "quasi-2D" : "planar") << (order == Order::list ? ", list" : ", memory"));
      auto after = [&](int threads, bool simd, bool rows) {
        use_threads(threads);
        World w = bed(simd, spatial, 3000, order, false, WorldConfig{}.memory_order_lasting, rows);
        REQUIRE_FALSE(w.setup_forces().failed);
        run_steps(
            w, 120, false,
            [&](int s) {
              if (s == 60) w.sort_by_cells();
            },
            [](int) {});
        return bits(w, spatial);
      };
      const auto scalar = after(1, false, false);
      CHECK(scalar.back() > 4000); // contacts: a loaded bed
      // Without the rows on 1-3 threads; with them (the other tests' path) on two.
      for (const auto& [threads, rows] :
           {std::pair{1, false}, std::pair{2, false}, std::pair{3, false}, std::pair{2, true}}) {
        INFO(threads << " threads, rows " << rows);
        const auto simd = after(threads, true, rows);
        REQUIRE(simd.size() == scalar.size());
        CHECK(std::memcmp(simd.data(), scalar.data(), scalar.size() * sizeof(double)) == 0);
      }
    }
#ifdef _OPENMP
  omp_set_num_threads(omp_get_num_procs());
#endif
}

TEST_CASE("quasi-2D: 1, 2 and 3 threads and the scalar kernel give the same bits",
          "[engine][threads][quasi2d]") {
  const auto one = state_after(1, true, true);
  CHECK(one.back() > 30000);
  for (int threads : {2, 3}) {
    const auto many = state_after(threads, true, true);
    INFO(threads << " threads");
    CHECK(std::memcmp(one.data(), many.data(), one.size() * sizeof(double)) == 0);
  }
  const auto scalar = state_after(2, false, true);
  CHECK(std::memcmp(one.data(), scalar.data(), one.size() * sizeof(double)) == 0);
  // The out-of-plane state really moved: forces across the box and in-plane spin torques.
  double fy = 0, tx = 0;
  for (std::size_t k = 0; k + 15 <= one.size(); k += 15)
    fy = std::max(fy, std::fabs(one[k + 12])), tx = std::max(tx, std::fabs(one[k + 13]));
  CHECK(fy > 0.0);
  CHECK(tx > 0.0);
#ifdef _OPENMP
  omp_set_num_threads(omp_get_num_procs());
#endif
}

TEST_CASE("one size for all: the kernels' common radius and mass give the scalar kernel's bits, "
          "on 1-3 threads",
          "[engine][threads]") {
  for (const bool spatial : {false, true}) {
    INFO((spatial ? "quasi-2D" : "planar"));
    const auto scalar = state_after(1, false, spatial, Order::automatic, false, false, true);
    CHECK(scalar.back() > 30000); // contacts: a loaded bed
    for (const int threads : {1, 2, 3}) {
      INFO(threads << " threads");
      const auto simd = state_after(threads, true, spatial, Order::automatic, false, false, true);
      CHECK(std::memcmp(scalar.data(), simd.data(), scalar.size() * sizeof(double)) == 0);
    }
  }
#ifdef _OPENMP
  omp_set_num_threads(omp_get_num_procs());
#endif
}

TEST_CASE("particles added to a one-size world keep the scalar kernel's and one thread's bits, of one "
          "size or another",
          "[engine][threads]") {
  for (const bool spatial : {false, true})
    for (const bool other_size : {false, true}) {
      INFO((spatial ? "quasi-2D" : "planar") << (other_size ? ", one of another size" : ""));
      std::vector<bool> touched;
      const auto simd = added_after(true, spatial, other_size, &touched);
      const auto scalar = added_after(false, spatial, other_size);
      CHECK(std::memcmp(scalar.data(), simd.data(), scalar.size() * sizeof(double)) == 0);
      // (On two threads the added particles join the threads' shares.)
      const auto one = added_after(true, spatial, other_size, nullptr, 1);
      CHECK(std::memcmp(one.data(), simd.data(), one.size() * sizeof(double)) == 0);
      for (const bool t : touched) CHECK(t);
    }
#ifdef _OPENMP
  omp_set_num_threads(omp_get_num_procs());
#endif
}

TEST_CASE("a state read after every step gives the bits of one read at the end only",
          "[engine][threads]") {
  // (The scalar kernel on two threads only: the longest test under the sanitizers in CI.)
  for (const bool spatial : {false, true})
    for (const bool simd : {true, false})
      for (const int threads : {1, 2}) {
        if (!simd && threads == 1) continue;
        INFO("spatial " << spatial << ", simd " << simd << ", threads " << threads);
        const auto read = state_after(threads, simd, spatial, Order::automatic, true);
        const auto owed = state_after(threads, simd, spatial);
        REQUIRE(read.size() == owed.size());
        CHECK(std::memcmp(read.data(), owed.data(), read.size() * sizeof(double)) == 0);
      }
#ifdef _OPENMP
  omp_set_num_threads(omp_get_num_procs());
#endif
}

TEST_CASE("the pairs in memory order give the bits of the list's order, on 1-3 threads",
          "[engine][threads]") {
  // Ids shuffled against memory (bed()): the two orders differ. Each particle sums its pairs
  // in ascending partner id in both, so no bit may change.
  for (const bool spatial : {false, true}) {
    INFO((spatial ? "quasi-2D" : "planar"));
    const auto list = state_after(1, true, spatial, Order::list);
    CHECK(list.back() > 30000);
    for (int threads : {1, 2, 3}) {
      INFO(threads << " threads");
      const auto memory = state_after(threads, true, spatial, Order::memory);
      CHECK(std::memcmp(list.data(), memory.data(), list.size() * sizeof(double)) == 0);
    }
    const auto scalar = state_after(1, false, spatial, Order::memory);
    CHECK(std::memcmp(list.data(), scalar.data(), list.size() * sizeof(double)) == 0);
  }
#ifdef _OPENMP
  omp_set_num_threads(omp_get_num_procs());
#endif
}

TEST_CASE("quasi-2D: the pairs taken into memory order once a list has lasted give the list's "
          "bits, on 1-3 threads",
          "[engine][threads]") {
  // memory_order_lasting = 1: every list switches on the step after its build (on one thread at
  // once, on several where the shares are next built: here at the sort of step 150).
  auto run = [](int threads, Order order, std::uint64_t lasting, bool through_steps) {
    use_threads(threads);
    World w = bed(true, true, 20000, order, false, lasting);
    REQUIRE_FALSE(w.setup_forces().failed);
    int in_memory = 0;
    run_steps(
        w, 300, through_steps,
        [&](int s) {
          if (s == 150) w.sort_by_cells();
        },
        [&](int) { in_memory += w.memory_order(); });
    if (order == Order::automatic && lasting > 0) CHECK(in_memory > 100);
    if (order == Order::list) CHECK(in_memory == 0);
    return bits(w, true);
  };
  const auto list = run(1, Order::list, 1, false);
  for (int threads = 1; threads <= 3; ++threads)
    for (bool through_steps : {false, true}) {
      INFO(threads << " threads, through steps() " << through_steps);
      const auto switched = run(threads, Order::automatic, 1, through_steps);
      REQUIRE(switched.size() == list.size());
      CHECK(std::memcmp(switched.data(), list.data(), list.size() * sizeof(double)) == 0);
    }
  use_threads(1);
}

TEST_CASE("placed particles: the list's update gives the bits of a full rebuild, on 1-3 threads",
          "[engine][threads]") {
  for (const bool spatial : {false, true}) {
    std::vector<std::size_t> full_sizes, updated_sizes;
    const auto full = placed_after(1, true, spatial, &full_sizes);
    int kept = 0; // the far placements after which the list stayed as it was
    const auto updated = placed_after(1, false, spatial, &updated_sizes, Order::automatic, &kept);
    INFO((spatial ? "quasi-2D" : "planar"));
    CHECK(full.back() > 5000); // contacts: a loaded bed
    CHECK(std::memcmp(full.data(), updated.data(), full.size() * sizeof(double)) == 0);
    // The lists did differ (the update is not a rebuild in disguise), and most far placements
    // kept the list (the others' steps rebuilt it for a particle that had moved half the skin).
    CHECK(full_sizes != updated_sizes);
    CHECK(kept >= 15);
    for (int threads : {2, 3}) {
      int kept_many = 0;
      const auto many =
          placed_after(threads, false, spatial, nullptr, Order::automatic, &kept_many);
      INFO(threads << " threads");
      CHECK(std::memcmp(full.data(), many.data(), full.size() * sizeof(double)) == 0);
      CHECK(kept_many == kept);
    }
    for (int threads : {1, 2, 3}) { // the pairs in memory order, through the list's updates
      const auto many = placed_after(threads, false, spatial, nullptr, Order::memory);
      INFO(threads << " threads, memory order");
      CHECK(std::memcmp(full.data(), many.data(), full.size() * sizeof(double)) == 0);
    }
  }
#ifdef _OPENMP
  omp_set_num_threads(omp_get_num_procs());
#endif
}

TEST_CASE("World::steps() gives the bits of a loop of step()s, on 1-3 threads",
          "[engine][threads]") {
  // Its ordinary steps run in one parallel region, with between() on the calling thread: the
  // beds above with their sort, reads, placements and the rebuilds these bring, in between().
  for (const bool spatial : {false, true}) {
    INFO((spatial ? "quasi-2D" : "planar"));
    // Reads in between() (the state, its energy, the highest touching particle: loops that
    // the waiting team runs with the calling thread) give what they give between step()s.
    const auto plain = state_after(1, true, spatial);
    std::vector<double> read;
    const auto placed =
        placed_after(1, false, spatial, nullptr, Order::automatic, nullptr, false, &read);
    for (const int threads : {1, 2, 3}) {
      INFO(threads << " threads");
      const auto one = state_after(threads, true, spatial, Order::automatic, threads == 2, true);
      CHECK(std::memcmp(plain.data(), one.data(), plain.size() * sizeof(double)) == 0);
      std::vector<std::size_t> sizes, sizes_steps;
      (void)placed_after(threads, false, spatial, &sizes);
      std::vector<double> read_steps;
      const auto many = placed_after(threads, false, spatial, &sizes_steps, Order::automatic,
                                     nullptr, true, &read_steps);
      CHECK(std::memcmp(placed.data(), many.data(), placed.size() * sizeof(double)) == 0);
      CHECK(sizes == sizes_steps); // the same list after every step
      REQUIRE(read_steps.size() == read.size());
      CHECK(std::memcmp(read.data(), read_steps.data(), read.size() * sizeof(double)) == 0);
    }
  }
#ifdef _OPENMP
  omp_set_num_threads(omp_get_num_procs());
#endif
}

TEST_CASE("World::steps() ends with an exception from between() or a failed step, as a loop "
          "of step()s would",
          "[engine][threads]") {
  const double d = 1e-3;
  for (const int threads : {1, 2, 3}) {
    INFO(threads << " threads");
    use_threads(threads);
    World a = bed(true, false, 3000), b = bed(true, false, 3000);
    REQUIRE_FALSE(a.setup_forces().failed);
    REQUIRE_FALSE(b.setup_forces().failed);
    // An exception in between() after the 7th step reaches the caller; the steps go on from
    // there, to the bits of 40 plain steps.
    int calls = 0;
    CHECK_THROWS_WITH(a.steps([&]() -> bool {
      if (++calls == 7) throw std::runtime_error("between");
      return true;
    }),
                      "between");
    CHECK(a.step_count() == 7);
    REQUIRE_FALSE(a.steps([&] { return a.step_count() < 40; }).failed);
    for (int s = 0; s < 40; ++s) REQUIRE_FALSE(b.step().failed);
    REQUIRE(a.step_count() == 40);
    const auto ba = bits(a, false), bb = bits(b, false);
    CHECK(std::memcmp(ba.data(), bb.data(), ba.size() * sizeof(double)) == 0);
    // A particle thrown down at the bed from 40 d above it at 100 m/s (a diameter a step):
    // every step rebuilds the list, and one fails on its overlap; steps() returns that
    // failure, at the step where the loop of step()s fails, without calling between() after.
    double top = 0.0;
    for (const double z : a.heights()) top = std::max(top, z);
    for (World* w : {&a, &b})
      w->place(w->index_of(11), {30 * d, 0.0, top + 40 * d}, {0.0, 0.0, -100.0}, {});
    StepFailure fb;
    while (!(fb = b.step()).failed) REQUIRE(b.step_count() < 200);
    std::uint64_t last_between = 0;
    const StepFailure fa = a.steps([&] {
      last_between = a.step_count();
      return true;
    });
    CHECK(fa.failed);
    CHECK(fa.what == fb.what);
    CHECK(a.step_count() == b.step_count());
    CHECK(last_between + 1 == a.step_count());
    CHECK(fa.what.find("overlap of") == 0);
    CHECK(a.step_count() > 70); // after some 40 steps of falling, each with a rebuild
  }
#ifdef _OPENMP
  omp_set_num_threads(omp_get_num_procs());
#endif
}

TEST_CASE("the highest touching particle is the brute-force one, on 1 and 2 threads",
          "[engine][threads]") {
  // A loaded bed of 3000 (every particle touches), a particle above it touching the left wall
  // only, and one above that a little apart from it (a candidate pair that does not touch).
  for (const bool spatial : {false, true})
    for (const int threads : {1, 2}) {
      use_threads(threads);
      World w = bed(true, spatial, 3000);
      REQUIRE_FALSE(w.setup_forces().failed);
      for (int s = 0; s < 20; ++s) REQUIRE_FALSE(w.step().failed);
      const double d = 1e-3;
      double bed_top = 0.0;
      for (const double z : w.heights()) bed_top = std::max(bed_top, z);
      const double rw = w.particles().radius[w.index_of(9)];
      const double rf = w.particles().radius[w.index_of(7)];
      const double zw = bed_top + 3 * d, gap = rw + rf + 0.05 * d; // the skin is 0.1 d
      w.place(w.index_of(9), {0.999 * rw, 0.0, zw}, {}, {});       // on the left wall
      w.place(w.index_of(7), {0.999 * rw + 0.6 * d, 0.0, zw + std::sqrt(gap * gap - 0.36 * d * d)},
              {}, {});
      REQUIRE_FALSE(w.step().failed); // the list updated: the two are a candidate pair
      // Brute force: every pair and every wall.
      const auto& p = w.particles();
      double top = 0.0;
      for (std::size_t i = 0; i < p.size(); ++i) {
        bool touches = false;
        for (std::size_t j = 0; j < p.size() && !touches; ++j) {
          if (j == i) continue;
          const double dx = p.x[i] - p.x[j], dz = p.z[i] - p.z[j];
          const double dy = spatial ? p.y[i] - p.y[j] : 0.0, rs = p.radius[i] + p.radius[j];
          touches = dx * dx + dy * dy + dz * dz < rs * rs;
        }
        for (const Wall& wall : w.walls())
          touches =
              touches ||
              (spatial ? wall_touches(wall, wall_contact(wall, Vec3{p.x[i], p.y[i], p.z[i]}),
                                      p.radius[i])
                       : wall_touches(wall, wall_contact(wall, Vec2{p.x[i], p.z[i]}), p.radius[i]));
        if (touches) top = std::max(top, p.z[i]);
      }
      INFO("spatial " << spatial << ", threads " << threads);
      CHECK(top == w.heights()[w.index_of(9)]); // the wall's particle
      CHECK(w.highest_touching() == top);
    }
#ifdef _OPENMP
  omp_set_num_threads(omp_get_num_procs());
#endif
}

TEST_CASE("the particles below a height are the brute-force ones, watched or not, on 1 and 2 "
          "threads",
          "[engine][threads]") {
  // A bed of 3000 (memory order is cell order: the particles below a height are runs with
  // gaps), listed below heights through it, and below the watched height after a step (the
  // list the step's last pass makes) and after a change of it (a fresh scan).
  for (const int threads : {1, 2}) {
    use_threads(threads);
    World w = bed(true, false, 3000);
    const double d = 1e-3;
    w.watch_below(4.3 * d);
    REQUIRE_FALSE(w.setup_forces().failed);
    for (int s = 0; s < 5; ++s) REQUIRE_FALSE(w.step().failed);
    auto brute = [&](double z) {
      std::vector<std::uint32_t> out;
      const auto h = w.heights();
      for (std::size_t i = 0; i < h.size(); ++i)
        if (h[i] < z) out.push_back(std::uint32_t(i));
      return out;
    };
    std::vector<std::uint32_t> got;
    for (const double z : {-1.0, 0.6 * d, 4.3 * d, 11.7 * d, 1.0}) {
      w.below(z, got);
      INFO("threads " << threads << ", below " << z / d << " d");
      CHECK(got == brute(z));
      CHECK((z < 0.0 ? got.empty() : got.size() > 0));
    }
    w.watch_below(7.9 * d);
    REQUIRE_FALSE(w.step().failed);
    w.below(7.9 * d, got);
    CHECK(got == brute(7.9 * d));
  }
#ifdef _OPENMP
  omp_set_num_threads(omp_get_num_procs());
#endif
}

TEST_CASE("a world whose thread count changes between steps keeps the bits of one thread",
          "[engine][threads]") {
  // The threads' shares outlive a change of the count: two threads, then one (which runs the
  // list itself), then two again, in list order and in memory order. The shares taken up
  // again must hold the shear that the one-thread steps left in the list.
  for (const bool spatial : {false, true})
    for (const Order order : {Order::list, Order::memory}) {
      INFO((spatial ? "quasi-2D" : "planar") << (order == Order::list ? ", list" : ", memory"));
      auto after = [&](bool switching) {
        use_threads(switching ? 2 : 1);
        World w = bed(true, spatial, 3000, order);
        REQUIRE_FALSE(w.setup_forces().failed);
        run_steps(
            w, 150, false,
            [&](int s) {
              if (switching && s == 50) use_threads(1);
              if (switching && s == 100) use_threads(2);
            },
            [](int) {});
        return bits(w, spatial);
      };
      const auto one = after(false), switched = after(true);
      CHECK(std::memcmp(one.data(), switched.data(), one.size() * sizeof(double)) == 0);
    }
#ifdef _OPENMP
  omp_set_num_threads(omp_get_num_procs());
#endif
}
