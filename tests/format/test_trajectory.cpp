// The trajectory format: lossless round trips, quantisation within half a quantum, random
// access, crash safety (a writer killed at random points), corruption of any byte, and the
// header failures, each with its own message.
#include <catch2/catch.hpp>

#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <sys/wait.h>
#include <unistd.h>

#include "rng.hpp"
#include "scratch.hpp"
#include "trajectory.hpp"

using namespace silo;
namespace fs = std::filesystem;

namespace {

const fs::path dir = silo::test::scratch("format");

TrajectoryHeader header(std::uint32_t n, Precision q = {}) {
  TrajectoryHeader h;
  h.particles = n;
  h.dt = 1e-5;
  h.scene_toml = "model = \"planar\"\n";
  h.radius.assign(n, 0.5e-3);
  h.recordings = {{"consecutive", false}, {"averages", true}};
  h.precision = q;
  return h;
}

// A frame of moving particles (a random subset for recording 0, all for recording 1).
Frame frame(Rng& rng, std::uint32_t n, std::uint64_t step, std::uint32_t rec) {
  Frame f;
  f.recording = rec, f.step = step, f.time = step * 1e-5;
  for (std::uint32_t id = 0; id < n; ++id) {
    if (rec == 0 && rng.uniform() < 0.5) continue;
    f.id.push_back(id);
    f.x.push_back(0.05 * id / n + 1e-6 * step), f.z.push_back(0.001 * std::sin(id + 1e-3 * step));
    f.vx.push_back(rng.uniform(-1, 1)), f.vz.push_back(rng.uniform(-1, 1)),
        f.w.push_back(rng.uniform(-500, 500));
    if (rec == 1)
      f.fx.push_back(rng.uniform(-1e-4, 1e-4)), f.fz.push_back(rng.uniform(-1e-4, 1e-4)),
          f.t.push_back(rng.uniform(-1e-8, 1e-8));
  }
  return f;
}

std::vector<Frame> write_file(const fs::path& p, const TrajectoryHeader& h, int frames) {
  Rng rng(3);
  std::vector<Frame> all;
  TrajectoryWriter w(p.string(), h, 16);
  for (int k = 0; k < frames; ++k) {
    all.push_back(frame(rng, h.particles, k, k % 3 == 2));
    w.write(all.back());
    if (k % 5 == 0) w.write(Event{Event::Kind::exited, std::uint64_t(k), k * 1e-5, 0.0, {1, 7}});
  }
  w.close();
  return all;
}

std::string bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void write_bytes(const fs::path& p, const std::string& s) {
  std::ofstream(p, std::ios::binary) << s;
}

} // namespace

TEST_CASE("lossless round trip keeps every bit, events in order", "[format]") {
  fs::create_directories(dir);
  const auto p = dir / "lossless.bin";
  const auto want = write_file(p, header(200), 100);
  TrajectoryReader in(p.string());
  CHECK(in.truncation().empty());
  CHECK(in.frame_count(0) + in.frame_count(1) == 100);
  Frame f;
  Event e;
  std::size_t k = 0, events = 0;
  int kind;
  while ((kind = in.next(f, e)) != 0) {
    if (kind == 2) {
      CHECK(e.step % 5 == 0);
      CHECK(e.ids == std::vector<std::uint32_t>{1, 7});
      ++events;
      continue;
    }
    const Frame& g = want.at(k++);
    REQUIRE(f.id == g.id);
    CHECK(f.step == g.step);
    CHECK(f.recording == g.recording);
    for (auto [a, b] :
         {std::pair{&f.x, &g.x}, {&f.z, &g.z}, {&f.vx, &g.vx}, {&f.vz, &g.vz}, {&f.w, &g.w}})
      CHECK(std::memcmp(a->data(), b->data(), 8 * a->size()) == 0);
    if (g.recording == 1)
      CHECK(std::memcmp(f.fx.data(), g.fx.data(), 8 * f.fx.size()) == 0);
    else
      CHECK(f.fx.empty()); // recording 0 stores no forces
  }
  CHECK(k == 100);
  CHECK(events == 20);
}

TEST_CASE("quantised values are within half a quantum", "[format]") {
  fs::create_directories(dir);
  const Precision q{1e-8, 1e-6, 1e-3, 1e-10, 1e-14};
  const auto p = dir / "quantized.bin";
  const auto want = write_file(p, header(200, q), 60);
  TrajectoryReader in(p.string());
  Frame f;
  std::size_t k = 0;
  double worst[5] = {0, 0, 0, 0, 0};
  while (in.next(f)) {
    const Frame& g = want.at(k++);
    for (std::size_t i = 0; i < f.size(); ++i) {
      worst[0] = std::max({worst[0], std::fabs(f.x[i] - g.x[i]) / q.position,
                           std::fabs(f.z[i] - g.z[i]) / q.position});
      worst[1] = std::max({worst[1], std::fabs(f.vx[i] - g.vx[i]) / q.velocity,
                           std::fabs(f.vz[i] - g.vz[i]) / q.velocity});
      worst[2] = std::max(worst[2], std::fabs(f.w[i] - g.w[i]) / q.omega);
      if (!g.fx.empty()) {
        worst[3] = std::max(worst[3], std::fabs(f.fx[i] - g.fx[i]) / q.force);
        worst[4] = std::max(worst[4], std::fabs(f.t[i] - g.t[i]) / q.torque);
      }
    }
  }
  // Half a quantum plus the rounding of (integer x quantum) in double.
  for (double v : worst) CHECK(v <= 0.5 + 1e-6);
}

TEST_CASE("random access by frame index and by step", "[format]") {
  fs::create_directories(dir);
  const auto p = dir / "random.bin";
  const auto want = write_file(p, header(100), 200);
  TrajectoryReader in(p.string());
  REQUIRE(in.chunks().size() > 5);
  std::vector<const Frame*> rec1;
  for (const auto& f : want)
    if (f.recording == 1) rec1.push_back(&f);
  Frame f;
  for (std::uint64_t i : {0ul, 1ul, 17ul, 40ul, 65ul}) {
    REQUIRE(in.frame_at(1, i, f));
    CHECK(f.step == rec1[i]->step);
    CHECK(f.x == rec1[i]->x);
  }
  CHECK_FALSE(in.frame_at(1, rec1.size(), f));
  // Recording 1 holds the steps k with k % 3 == 2 (101 is one), recording 0 the others.
  REQUIRE(in.frame_at_step(0, 101, f));
  CHECK(f.step == 102);
  REQUIRE(in.frame_at_step(1, 100, f));
  CHECK(f.step == 101);
  CHECK_FALSE(in.frame_at_step(1, 1000, f));
}

TEST_CASE("a corrupted byte anywhere gives a checksum or corruption error, never a crash",
          "[format]") {
  fs::create_directories(dir);
  const auto p = dir / "corrupt_src.bin", q = dir / "corrupt.bin";
  write_file(p, header(50), 40);
  const std::string good = bytes(p);
  std::mt19937_64 rng(5);
  int errors = 0, trials = 0;
  for (std::size_t pos = 0; pos < good.size(); pos += 1 + rng() % 37) {
    std::string bad = good;
    bad[pos] = char(bad[pos] ^ (1 + rng() % 255));
    write_bytes(q, bad);
    ++trials;
    try {
      TrajectoryReader in(q.string());
      Frame f;
      Event e;
      while (in.next(f, e) != 0) {
      }
      // Only bytes of the footer (a damaged index is rebuilt by scanning) may pass.
      CHECK(pos >= good.size() - 16 - 4 - 8 - 44 * in.chunks().size() - 100);
    } catch (const TrajectoryError& e) {
      ++errors;
      const std::string m = e.what();
      CHECK((m.find("chunk") != std::string::npos || m.find("header") != std::string::npos ||
             m.find("magic") != std::string::npos || m.find("version") != std::string::npos));
    }
  }
  CHECK(errors > trials * 9 / 10);
}

TEST_CASE("a chunk size past the end of the file is corruption, not a read beyond its buffer",
          "[format]") {
  // What the fuzzer found: a chunk header's payload size near 2^64, whose sum with the header's
  // size wrapped around to less than the header, and the footer's index agreeing with that sum
  // (its checksum made again), so that the chunk's checksum ran past its buffer.
  fs::create_directories(dir);
  const auto p = dir / "wrap_src.bin", q = dir / "wrap.bin";
  write_file(p, header(50), 40);
  std::string bad = bytes(p);
  std::uint64_t first = 0;
  {
    TrajectoryReader in(p.string());
    REQUIRE(in.chunks().size() > 1);
    first = in.chunks()[0].offset;
  }
  // A chunk header: tag, frame ranges (20 bytes and 16 per recording), raw size, payload size,
  // checksum; an index entry: offset, frame ranges, stored size, raw size.
  const std::size_t ranges = 20 + 16 * 2, header_bytes = 4 + ranges + 8 + 8 + 4;
  auto put64 = [&](std::size_t at, std::uint64_t v) { std::memcpy(&bad[at], &v, 8); };
  put64(first + 4 + ranges + 8, ~std::uint64_t(0));
  std::uint64_t idx = 0;
  std::memcpy(&idx, &bad[bad.size() - 16], 8);
  put64(idx + 4 + 8 + 8 + ranges, header_bytes - 1); // the wrapped sum
  const std::size_t crc_at = bad.size() - 16 - 4;
  const std::uint32_t crc = crc32(&bad[idx], crc_at - idx);
  std::memcpy(&bad[crc_at], &crc, 4);
  write_bytes(q, bad);
  bool stopped = false;
  try {
    TrajectoryReader in(q.string());
    Frame f;
    Event e;
    while (in.next(f, e) != 0) {
    }
    stopped = !in.truncation().empty(); // the index refused, the scan ends at the chunk
  } catch (const TrajectoryError& e) {
    stopped = std::string(e.what()).find("chunk") != std::string::npos;
  }
  CHECK(stopped);
}

TEST_CASE("header failures each have their own message", "[format]") {
  fs::create_directories(dir);
  const auto p = dir / "hdr_src.bin", q = dir / "hdr.bin";
  write_file(p, header(50), 10);
  const std::string good = bytes(p);
  auto message = [&](const std::string& content) -> std::string {
    write_bytes(q, content);
    try {
      TrajectoryReader in(q.string());
    } catch (const TrajectoryError& e) {
      return e.what();
    }
    return "";
  };
  CHECK(message("").find("empty") != std::string::npos);
  CHECK(message("NOTSILO!and more").find("wrong magic") != std::string::npos);
  CHECK(message(good.substr(0, 30)).find("header is truncated") != std::string::npos);
  std::string newer = good;
  newer[8] = 9;
  CHECK(message(newer).find("version 9 is newer") != std::string::npos);
  std::string flipped = good;
  flipped[40] = char(flipped[40] ^ 0x20);
  CHECK(message(flipped).find("header is corrupt") != std::string::npos);
  // A refused file leaves no file descriptor open (the fuzzer found this one).
  for (int k = 0; k < 2000; ++k) CHECK(!message("NOTSILO!").empty());
  CHECK(message(good).empty());
}

TEST_CASE("a writer killed at random moments leaves every complete chunk readable",
          "[format][crash]") {
  fs::create_directories(dir);
  std::mt19937_64 rng(17);
  for (int trial = 0; trial < 8; ++trial) {
    const auto p = dir / ("killed_" + std::to_string(trial) + ".bin");
    fs::remove(p);
    const pid_t pid = fork();
    if (pid == 0) { // the child writes frames forever, flushing each chunk
      Rng r(3);
      TrajectoryWriter w(p.string(), header(300), 4);
      for (std::uint64_t k = 0;; ++k) w.write(frame(r, 300, k, 1));
    }
    // Wait for the child to have written the header (a loaded machine may not run it at once),
    // then kill it at a random moment while it writes chunks.
    for (int wait = 0; wait < 2000; ++wait) {
      std::error_code ec;
      if (fs::file_size(p, ec) >= 64 && !ec) break;
      usleep(5000);
    }
    usleep(useconds_t(20000 + rng() % 200000));
    kill(pid, SIGKILL);
    int status;
    waitpid(pid, &status, 0);
    TrajectoryReader in(p.string());
    Frame f;
    std::uint64_t n = 0, last = 0;
    while (in.next(f)) last = f.step, ++n;
    INFO("trial " << trial << ": " << n << " frames, " << in.truncation());
    CHECK(n == in.frame_count(1));
    CHECK((n == 0 || last == n - 1)); // frames 0 .. n-1, none lost before the cut
    // No footer: said either way, the frame count in the message.
    CHECK(
        (in.truncation().find("truncated after frame " + std::to_string(n)) != std::string::npos ||
         in.truncation().find("ends after frame " + std::to_string(n) + " ") != std::string::npos));
  }
}

TEST_CASE("a real silo run killed with SIGKILL leaves a readable trajectory", "[format][crash]") {
  // A small silo started from a settled packing (so that it records from its first steps)
  // and killed at random moments while it records.
  fs::create_directories(dir);
  const auto scene = dir / "killed_silo.toml";
  std::ofstream(scene)
      << "[silo]\nwidth_d = 20.0\nheight_d = 40.0\noutlet_d = 5.0\nparticles = 300\n"
         "[protocol]\nwarmup_steps = 0\nfill_batches = 3\n[record]\n"
         "consecutive_frames = 100000\naverage_frames = 0\n";
  const auto packing = dir / "killed_silo_packing.bin";
  fs::remove_all(dir / "killed_silo_pack");
  const std::string pack_cmd =
      "timeout -s KILL 600 " + std::string(SILO_RUN_EXE) + " " + scene.string() +
      " --quiet --save-packing " + packing.string() + " --out " +
      (dir / "killed_silo_pack").string() +
      " --interrupt-at-step 40000 > /dev/null 2>&1"; // stop soon after opening
  std::system(pack_cmd.c_str());
  REQUIRE(fs::exists(packing));
  std::mt19937_64 rng(23);
  int with_frames = 0;
  for (int trial = 0; trial < 6; ++trial) {
    const auto out = dir / ("killed_silo_" + std::to_string(trial));
    fs::remove_all(out);
    const double delay = 0.2 + 0.1 * double(rng() % 8);
    const std::string cmd = "timeout -s KILL " + std::to_string(delay) + " " + SILO_RUN_EXE + " " +
                            scene.string() + " --quiet --from-packing " + packing.string() +
                            " --out " + out.string() + " > /dev/null 2>&1";
    const int status = std::system(cmd.c_str());
    if (WEXITSTATUS(status) == 0) continue; // finished before the kill: nothing to check
    const auto traj = out / "traj.bin";
    if (!fs::exists(traj) || fs::file_size(traj) < 64) continue; // killed before the header
    TrajectoryReader in(traj.string());
    Frame f;
    Event e;
    std::uint64_t frames = 0, last = 0;
    int kind;
    while ((kind = in.next(f, e)) != 0)
      if (kind == 1) {
        CHECK((frames == 0 || f.step == last + 1)); // consecutive, none missing
        last = f.step, ++frames;
      }
    INFO("killed after " << delay << " s: " << frames << " frames; " << in.truncation());
    CHECK(frames == in.frame_count(0));
    // No footer, which is always said: an incomplete last chunk, or the missing index after
    // a clean chunk boundary.
    const bool boundary = in.data_end() == fs::file_size(traj);
    CHECK(in.truncation().find(boundary ? "without its index" : "the last chunk is incomplete") !=
          std::string::npos);
    with_frames += frames > 0;
  }
  CHECK(with_frames >= 1);
}
