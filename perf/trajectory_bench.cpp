// Trajectory storage: size, speed, and what quantisation does to contacts and collisions.
//
//   trajectory_bench LOSSLESS.bin WINDOW_D OUTLET_X0 OUTLET_X1
//
// Reads a lossless recording (the consecutive frames of a silo run, stride 1), re-encodes it at
// several precisions, and reports for each: bytes per particle-frame (against raw float32 and
// float64 of x, z, vx, vz, omega), write and read throughput, the fraction of contact-frames
// that differ from the lossless (= the engine's own) contact sets, and the relative change of
// the number of collisions whose contact point lies in the D x D window above the outlet.
// perf/trajectory_size.sh runs it on the reference silo; results in docs/trajectory-size.md.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "contacts.hpp"
#include "trajectory.hpp"

using namespace silo;

namespace {

struct Contacts {
  std::vector<std::vector<std::uint64_t>> per_frame; // sorted pair keys (stable ids)
  std::uint64_t collisions_in_window = 0;
};

// The replay's own contact matrix and contact point (replay/contacts.hpp): one definition.
Contacts contacts(const std::vector<Frame>& frames, const std::vector<double>& radius, double wx0,
                  double wx1, double wz1) {
  Contacts c;
  ContactFinder finder;
  std::vector<std::uint64_t> keys;
  for (std::size_t t = 0; t < frames.size(); ++t) {
    const Frame& f = frames[t];
    finder.find(f, radius, keys);
    if (t > 0) {
      const auto& prev = c.per_frame.back();
      const auto& r = finder.radius();
      for (std::size_t k = 0; k < keys.size(); ++k) {
        if (std::binary_search(prev.begin(), prev.end(), keys[k])) continue;
        const auto a = finder.first()[k], b = finder.second()[k];
        const Point p = contact_point(f.x[a], f.z[a], r[a], f.x[b], f.z[b], r[b]);
        if (p.x >= wx0 && p.x <= wx1 && p.z >= 0.0 && p.z <= wz1) ++c.collisions_in_window;
      }
    }
    c.per_frame.push_back(keys);
  }
  return c;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

} // namespace

// Writes a synthetic lossless trajectory of about `gb` GB (random walks of 5000 particles,
// full frames), for the streaming-memory check of perf/trajectory_stream.sh.
int synthetic(double gb, const std::string& path) {
  TrajectoryHeader h;
  h.particles = 5000;
  h.dt = 1e-5;
  h.scene_toml = "# synthetic\n";
  h.radius.assign(h.particles, 0.5e-3);
  h.recordings = {{"averages", true}};
  TrajectoryWriter w(path, h);
  Frame f;
  f.id.resize(h.particles);
  for (auto* v : {&f.x, &f.z, &f.vx, &f.vz, &f.w, &f.fx, &f.fz, &f.t}) v->assign(h.particles, 0.0);
  std::uint64_t state = 1;
  auto u = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return double(state >> 11) * 0x1.0p-53 - 0.5;
  };
  for (std::uint32_t k = 0; k < h.particles; ++k)
    f.id[k] = k, f.x[k] = 0.05 * u(), f.z[k] = 0.1 * u();
  const auto frames = std::uint64_t(gb * 1e9 / (h.particles * 8.0 * 8.0));
  for (std::uint64_t s = 0; s < frames; ++s) {
    f.step = s, f.time = s * h.dt;
    for (std::uint32_t k = 0; k < h.particles; ++k) {
      f.x[k] += 1e-6 * u(), f.z[k] += 1e-6 * u();
      f.vx[k] = u(), f.vz[k] = u(), f.w[k] = 100 * u(), f.fx[k] = 1e-4 * u(), f.fz[k] = 1e-4 * u(),
      f.t[k] = 1e-9 * u();
    }
    w.write(f);
  }
  w.close();
  return 0;
}

int main(int argc, char** argv) {
  if (argc == 4 && std::string(argv[1]) == "--synthetic-gb")
    return synthetic(std::stod(argv[2]), argv[3]);
  if (argc != 5) {
    std::fprintf(stderr,
                 "usage: trajectory_bench LOSSLESS.bin WINDOW_D_m WINDOW_X0_m WINDOW_X1_m\n");
    return 2;
  }
  const std::string path = argv[1];
  const double wz1 = std::stod(argv[2]), wx0 = std::stod(argv[3]), wx1 = std::stod(argv[4]);
  TrajectoryReader in(path);
  const TrajectoryHeader h0 = in.header();
  std::vector<Frame> frames;
  Frame f;
  while (in.next(f))
    if (f.recording == 0) frames.push_back(f);
  std::uint64_t pf = 0;
  for (const auto& fr : frames) pf += fr.size();
  const double d = 2 * h0.radius.at(0);
  std::printf("# %zu consecutive frames, %llu particle-frames, d = %g m\n", frames.size(),
              (unsigned long long)pf, d);
  const Contacts ref = contacts(frames, h0.radius, wx0, wx1, wz1);
  std::uint64_t contact_frames = 0;
  for (const auto& s : ref.per_frame) contact_frames += s.size();
  std::printf("# lossless: %llu contact-frames, %llu collisions in the window\n",
              (unsigned long long)contact_frames, (unsigned long long)ref.collisions_in_window);
  std::printf("\n| storage | position quantum | velocity | omega | bytes / particle-frame | vs "
              "float32 | write MB/s | read MB/s | read particle-frames/s | contact-frames "
              "differing | collisions in window vs lossless |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::printf("| raw float32 (x, z, vx, vz, omega) | – | – | – | 20 | 1 | | | | | |\n");
  std::printf("| raw float64 | – | – | – | 40 | 2 | | | | | |\n");
  struct Option {
    const char* name;
    Precision q;
  };
  const double vg = std::sqrt(9.81 * d), wg = std::sqrt(9.81 / d);
  const std::vector<Option> options = {
      {"lossless", {}},
      {"quantized", {1e-6 * d, 1e-6, 1e-3, 1e-10, 1e-14}},
      {"quantized", {1e-6 * d, 1e-5, 1e-2, 1e-10, 1e-14}},
      {"quantized (default)", {1e-6 * d, 1e-4, 1e-1, 1e-10, 1e-14}},
      {"quantized", {1e-5 * d, 1e-4, 1e-1, 1e-10, 1e-14}},
      {"quantized", {1e-4 * d, 1e-4, 1e-1, 1e-10, 1e-14}},
      {"quantized", {1e-3 * d, 1e-4, 1e-1, 1e-10, 1e-14}},
      {"XTC-style: 1e-3 of d, sqrt(g d), sqrt(g/d)",
       {1e-3 * d, 1e-3 * vg, 1e-3 * wg, 1e-10, 1e-14}},
  };
  const std::string tmp = path + ".bench";
  for (const auto& o : options) {
    TrajectoryHeader h = h0;
    h.precision = o.q;
    h.recordings = {{"consecutive", false}};
    auto t0 = std::chrono::steady_clock::now();
    {
      TrajectoryWriter w(tmp, h);
      for (auto fr : frames) {
        fr.recording = 0;
        fr.fx.clear(), fr.fz.clear(), fr.t.clear();
        w.write(fr);
      }
      w.close();
    }
    const double tw = seconds_since(t0);
    TrajectoryReader r(tmp);
    std::uint64_t stored = 0, raw = 0;
    for (const auto& c : r.chunks()) stored += c.stored_bytes, raw += c.raw_bytes;
    std::vector<Frame> back;
    t0 = std::chrono::steady_clock::now();
    while (r.next(f)) back.push_back(f);
    const double tr = seconds_since(t0);
    const Contacts got = contacts(back, h0.radius, wx0, wx1, wz1);
    std::uint64_t differ = 0;
    for (std::size_t t = 0; t < frames.size(); ++t) {
      std::vector<std::uint64_t> sd;
      std::set_symmetric_difference(ref.per_frame[t].begin(), ref.per_frame[t].end(),
                                    got.per_frame[t].begin(), got.per_frame[t].end(),
                                    std::back_inserter(sd));
      differ += sd.size();
    }
    const double bpf = double(stored) / double(pf);
    const double mb = double(pf) * 20.0 / 1e6; // MB of raw float32 moved, as the common unit
    std::printf("| %s | %s | %g | %g | %.3f | %.3f | %.0f | %.0f | %.3g | %.2e | %+.3f %% |\n",
                o.name, o.q.lossless() ? "–" : (std::to_string(o.q.position / d) + " d").c_str(),
                o.q.velocity, o.q.omega, bpf, bpf / 20.0, mb / tw, mb / tr, double(pf) / tr,
                double(differ) / double(contact_frames),
                100.0 * (double(got.collisions_in_window) - double(ref.collisions_in_window)) /
                    double(std::max<std::uint64_t>(1, ref.collisions_in_window)));
  }
  std::remove(tmp.c_str());
  std::printf("\n(write and read MB/s count 20 bytes per particle-frame, the raw float32 size, "
              "so that the rows compare)\n");
  return 0;
}
