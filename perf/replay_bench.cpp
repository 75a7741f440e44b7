// The replay's speed: particle-frames per second of the collision pass (contact matrix, new
// contacts, contact points in the window) and of the whole analysis, per core, on the
// consecutive frames of a real trajectory decoded into memory first (so decoding is timed
// separately), with the peak memory.
//
//   replay_bench TRAJ.bin [REPEATS]
//
// perf/replay_bench.sh runs it on the reference silo; results in docs/replay.md.
#include <chrono>
#include <cstdio>
#include <string>
#include <sys/resource.h>
#include <vector>

#include "analysis.hpp"
#include "contacts.hpp"

using namespace silo;

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
long peak_rss_kb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}
} // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: replay_bench TRAJ.bin [REPEATS]\n");
    return 2;
  }
  const int repeats = argc > 2 ? std::stoi(argv[2]) : 3;
  TrajectoryReader in(argv[1]);
  const long rss0 = peak_rss_kb();
  // Decoding, streamed (what silo_replay pays before analysing), timed on its own.
  auto t0 = std::chrono::steady_clock::now();
  std::vector<Frame> frames;
  std::vector<Event> events;
  std::uint64_t pf = 0;
  {
    Frame f;
    Event e;
    int kind;
    while ((kind = in.next(f, e)) != 0) {
      if (kind == 2) {
        events.push_back(e);
      } else if (in.header().recordings[f.recording].name == "consecutive") {
        pf += f.size();
        frames.push_back(f);
      }
    }
  }
  const double decode = seconds_since(t0);
  std::printf("# %s: %zu consecutive frames, %llu particle-frames (%.1f per frame)\n", argv[1],
              frames.size(), (unsigned long long)pf, double(pf) / double(frames.size()));
  std::printf(
      "| pass | seconds | particle-frames/s | ns per particle-frame |\n|---|---|---|---|\n");
  std::printf("| decode (whole file, streamed) | %.3f | %.3g | %.1f |\n", decode, pf / decode,
              1e9 * decode / pf);
  {
    // The contact matrix alone (replay/contacts.hpp), the bulk of the collision pass.
    ContactFinder finder;
    std::vector<std::uint64_t> keys;
    double best = 1e300;
    std::uint64_t contacts = 0;
    for (int rep = 0; rep < repeats; ++rep) {
      t0 = std::chrono::steady_clock::now();
      contacts = 0;
      for (const auto& f : frames) {
        finder.find(f, in.header().radius, keys);
        contacts += keys.size();
      }
      best = std::min(best, seconds_since(t0));
    }
    std::printf("| contact matrix alone (%.2f contacts per particle) | %.3f | %.3g | %.1f |\n",
                double(contacts) / double(pf), best, pf / best, 1e9 * best / pf);
  }
  for (bool only : {true, false}) {
    double best = 1e300;
    std::uint64_t collisions = 0;
    const long before = peak_rss_kb();
    for (int rep = 0; rep < repeats; ++rep) {
      AnalysisOptions opt;
      opt.collisions_only = only;
      opt.allow_coarse_stride = true;
      Analysis a(in.header(), opt);
      t0 = std::chrono::steady_clock::now();
      std::size_t e = 0;
      for (const auto& f : frames) {
        while (e < events.size() && events[e].step <= f.step) a.add(events[e++]);
        a.add(f);
      }
      const double s = seconds_since(t0);
      best = std::min(best, s);
      if (!only) collisions = a.finish().collisions;
    }
    std::printf("| %s | %.3f | %.3g | %.1f |\n",
                only ? "collision pass" : "whole analysis (finish excluded)", best, pf / best,
                1e9 * best / pf);
    if (!only)
      std::printf("# %llu collisions in the window; peak RSS %ld MB (%ld MB before the frames "
                  "were loaded, %ld MB before the analyses)\n",
                  (unsigned long long)collisions, peak_rss_kb() / 1024, rss0 / 1024, before / 1024);
  }
  return 0;
}
