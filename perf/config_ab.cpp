// Two settings of the engine that no bit depends on, timed against each other in one process:
// two worlds of the same explicit scene, one with each setting, stepped in turn in blocks of
// steps (A B B A ...), so that the machine's swings of speed, which last seconds on the
// project's shared machines, fall on both alike. Reports the time of each and the ratio per
// pair of blocks, and checks that both worlds end in the same state, bit for bit.
//
//   config_ab SCENE.toml --a KEY=VALUE --b KEY=VALUE [--steps N] [--block K] [--warm W]
//
// --warm W: both worlds first step W steps untimed (a bed's loading, say).
//
// Keys: pair_order = auto|list|memory, simd = 0|1, common_sizes = 0|1, dense_from = FRACTION,
// memory_order_lasting = STEPS, force_rows = 0|1, carry_shares = 0|1, threads = N; several
// settings on a side separated by commas (add a key where a new setting needs a measure).
// The threads are OMP_NUM_THREADS, or for a side with threads = N, N (set before each of its
// blocks): --a threads=1 --b threads=2 times the speed-up from one thread to two in one
// process, the swings of the machine's speed falling on both alike, and checks that the two
// end in the same bits. The scene's sort_every is kept (both worlds sort alike).
//
// Also printed: each side's fastest block and their ratio (the least disturbed blocks: another
// tenant's load slows a side with more threads the more, so a contended spell lowers the
// median's speed-up; the fastest blocks may hold different steps of the run, so they are a
// second reading beside the median, not a replacement for it).
//
// A bias: on a scene larger than the caches (a lattice bed of 10^5 particles, 2026-12-24), a
// setting against itself read 0.82-0.97 (world b, built second, the faster; the small
// comparison decks read 0.997-0.999). There, time both orders (--a X --b Y, then --a Y --b X)
// and take the square root of the first ratio over the second, which cancels it.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "run.hpp"

using namespace silo;

namespace {

[[noreturn]] void usage(const std::string& why) {
  std::fprintf(stderr,
               "config_ab: %s\nusage: config_ab SCENE.toml --a KEY=VALUE --b KEY=VALUE "
               "[--steps N] [--block K] [--warm W]\n  keys: pair_order=auto|list|memory, simd=0|1, "
               "common_sizes=0|1, dense_from=FRACTION, memory_order_lasting=STEPS, force_rows=0|1, "
               "carry_shares=0|1, threads=N (KEY=VALUE,KEY=VALUE: several)\n",
               why.c_str());
  std::exit(2);
}

// The setting key=value applied to c, or (threads) to the side's thread count.
void apply_one(WorldConfig& c, int& threads, const std::string& setting) {
  const auto eq = setting.find('=');
  if (eq == std::string::npos) usage("a setting is KEY=VALUE, not '" + setting + "'");
  const std::string key = setting.substr(0, eq), value = setting.substr(eq + 1);
  if (key == "threads") {
    char* end = nullptr;
    const long n = std::strtol(value.c_str(), &end, 10);
    if (value.empty() || *end || n < 1 || n > 1024)
      usage("threads is a count from 1 to 1024, not '" + value + "'");
#ifndef _OPENMP
    if (n != 1) usage("threads above 1 need a build with OpenMP");
#endif
    threads = int(n);
  } else if (key == "pair_order") {
    if (!pair_order_named(value, c.pair_order))
      usage("pair_order is auto, list or memory, not '" + value + "'");
  } else if (key == "common_sizes") {
    if (value != "0" && value != "1") usage("common_sizes is 0 or 1, not '" + value + "'");
    c.common_sizes = value == "1";
  } else if (key == "dense_from") {
    char* end = nullptr;
    c.dense_from = std::strtod(value.c_str(), &end);
    if (value.empty() || *end || !(c.dense_from >= 0.0 && c.dense_from <= 1.0))
      usage("dense_from is a fraction in [0, 1], not '" + value + "'");
  } else if (key == "memory_order_lasting") {
    char* end = nullptr;
    const unsigned long long n = std::strtoull(value.c_str(), &end, 10);
    if (value.empty() || *end)
      usage("memory_order_lasting is a count of steps, not '" + value + "'");
    c.memory_order_lasting = n;
  } else if (key == "force_rows") {
    if (value != "0" && value != "1") usage("force_rows is 0 or 1, not '" + value + "'");
    c.force_rows = value == "1";
  } else if (key == "carry_shares") {
    if (value != "0" && value != "1") usage("carry_shares is 0 or 1, not '" + value + "'");
    c.carry_shares = value == "1";
  } else if (key == "simd") {
    if (value != "0" && value != "1") usage("simd is 0 or 1, not '" + value + "'");
    c.simd = value == "1";
  } else {
    usage("unknown key '" + key + "'");
  }
}

// Settings separated by commas (KEY=VALUE,KEY=VALUE), applied in order.
void apply_setting(WorldConfig& c, int& threads, const std::string& settings) {
  std::size_t at = 0;
  for (;;) {
    const std::size_t comma = settings.find(',', at);
    apply_one(c, threads, settings.substr(at, comma - at));
    if (comma == std::string::npos) return;
    at = comma + 1;
  }
}

bool same_state(const Particles& a, const Particles& b) {
  auto same = [](const std::vector<double>& u, const std::vector<double>& v) {
    return u.size() == v.size() &&
           (u.empty() || std::memcmp(u.data(), v.data(), 8 * u.size()) == 0);
  };
  return a.id == b.id && same(a.x, b.x) && same(a.z, b.z) && same(a.vx, b.vx) && same(a.vz, b.vz) &&
         same(a.w, b.w) && same(a.y, b.y) && same(a.vy, b.vy) && same(a.wx, b.wx) &&
         same(a.wz, b.wz);
}

} // namespace

int main(int argc, char** argv) {
  if (argc < 2) usage("no scene");
  std::string scene_path, sa, sb;
  std::uint64_t steps = 4000, block = 100, warm = 0;
  for (int k = 1; k < argc; ++k) {
    const std::string arg = argv[k];
    auto next = [&]() -> std::string {
      if (k + 1 >= argc) usage(arg + " needs a value");
      return argv[++k];
    };
    if (arg == "--a")
      sa = next();
    else if (arg == "--b")
      sb = next();
    else if (arg == "--steps")
      steps = std::stoull(next());
    else if (arg == "--block")
      block = std::stoull(next());
    else if (arg == "--warm")
      warm = std::stoull(next());
    else if (!arg.empty() && arg[0] != '-' && scene_path.empty())
      scene_path = arg;
    else
      usage("bad argument " + arg);
  }
  if (scene_path.empty() || sa.empty() || sb.empty()) usage("a scene, --a and --b are needed");
  if (block == 0 || steps < 2 * block) usage("--steps must hold two blocks of at least one step");
  const Scene scene = load_scene(scene_path);
  int threads_a = 0, threads_b = 0; // 0: OMP_NUM_THREADS
  World a = make_world(scene, [&](WorldConfig& c) { apply_setting(c, threads_a, sa); });
  World b = make_world(scene, [&](WorldConfig& c) { apply_setting(c, threads_b, sb); });
#ifdef _OPENMP
  const int threads_default = omp_get_max_threads();
#endif
  auto use_threads = [&](int n) {
#ifdef _OPENMP
    omp_set_num_threads(n > 0 ? n : threads_default);
#else
    (void)n;
#endif
  };
  for (World* w : {&a, &b}) {
    use_threads(w == &a ? threads_a : threads_b);
    if (auto f = w->setup_forces(); f.failed)
      return std::fprintf(stderr, "%s\n", f.what.c_str()), 3;
  }

  std::uint64_t done_a = 0, done_b = 0;
  auto run = [&](World& w, std::uint64_t& done, std::uint64_t count) {
    use_threads(&w == &a ? threads_a : threads_b);
    std::uint64_t left = count;
    // Before step k (from 1), as run_scene() sorts: also where k begins a block.
    auto sort_due = [&] {
      if (scene.sort_every && (done + 1) % scene.sort_every == 0) w.sort_by_cells();
    };
    const auto t0 = std::chrono::steady_clock::now();
    sort_due();
    const auto f = w.steps([&] {
      ++done;
      if (--left == 0) return false;
      sort_due();
      return true;
    });
    if (f.failed) std::fprintf(stderr, "config_ab: %s\n", f.what.c_str()), std::exit(3);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  if (warm > 0) run(a, done_a, warm), run(b, done_b, warm); // untimed
  double ta = 0.0, tb = 0.0;
  std::vector<double> ratios; // b's time over a's, per pair of blocks
  double fastest_a = INFINITY, fastest_b = INFINITY;
  for (std::uint64_t k = 0; k + block <= steps; k += block) {
    double x, y;
    if ((k / block) % 2 == 0)
      x = run(a, done_a, block), y = run(b, done_b, block);
    else
      y = run(b, done_b, block), x = run(a, done_a, block);
    ta += x, tb += y;
    fastest_a = std::min(fastest_a, x), fastest_b = std::min(fastest_b, y);
    ratios.push_back(y / x);
  }
  std::sort(ratios.begin(), ratios.end());
  auto q = [&](double f) { return ratios[std::size_t(f * double(ratios.size() - 1) + 0.5)]; };
  const std::uint64_t timed = done_a - warm;
  const double ps = double(scene.particles.size()) * double(timed);
  std::printf("%s: %zu particles, %llu steps each in blocks of %llu (after %llu untimed)\n",
              scene_path.c_str(), scene.particles.size(), (unsigned long long)timed,
              (unsigned long long)block, (unsigned long long)warm);
  std::printf("a (%s): %.3f s, %.3g particle-steps/s\n", sa.c_str(), ta, ps / ta);
  std::printf("b (%s): %.3f s, %.3g particle-steps/s\n", sb.c_str(), tb, ps / tb);
  std::printf(
      "b/a time: total %.4f, per pair of blocks median %.4f (quartiles %.4f, %.4f; %zu pairs)\n",
      tb / ta, q(0.5), q(0.25), q(0.75), ratios.size());
  // Each side's fastest block: a second reading (the file's head).
  std::printf("fastest blocks: a %.4f s, b %.4f s, b/a %.4f\n", fastest_a, fastest_b,
              fastest_b / fastest_a);
  const bool same = same_state(a.particles(), b.particles());
  std::printf("end states: %s\n", same ? "the same bits" : "DIFFERENT");
  return same ? 0 : 1;
}
