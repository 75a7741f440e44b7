// The silo protocol on small silos (CI-sized): particle conservation across re-insertion and
// arch removal, no overlap at insertion, determinism, bitwise resume, repeated clogs at
// D = 3 d, settled packings, and bad silo input. Runs the real silo_run binary.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <sys/wait.h>

#include "scratch.hpp"
#include "trajectory.hpp"

namespace fs = std::filesystem;

namespace {

const fs::path root = silo::test::scratch("protocol");

// A 20 d x 40 d silo; `extra` adds keys to [record].
std::string small_silo(double outlet, int n, const std::string& extra = "", int average_frames = 40,
                       int average_every = 250) {
  std::ostringstream os;
  os << "[silo]\nwidth_d = 20.0\nheight_d = 40.0\noutlet_d = " << outlet << "\nparticles = " << n
     << "\n[protocol]\nwarmup_steps = 2000\nfill_batches = 3\n[record]\nconsecutive_frames = 100\n"
     << "average_frames = " << average_frames << "\naverage_every_steps = " << average_every << "\n"
     << extra;
  return os.str();
}

int run(const std::string& scene_text, const std::string& name, const std::string& args = "",
        std::string* err = nullptr) {
  fs::create_directories(root);
  const fs::path scene = root / (name + ".toml"), e = root / (name + ".err");
  std::ofstream(scene) << scene_text;
  const std::string cmd = std::string(SILO_RUN_EXE) + " " + scene.string() + " --quiet --out " +
                          (root / name).string() + " " + args + " > /dev/null 2> " + e.string();
  const int status = std::system(cmd.c_str());
  if (err) {
    std::ifstream in(e);
    *err = {std::istreambuf_iterator<char>(in), {}};
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

std::string summary_without_wall_times(const fs::path& p) {
  std::istringstream in(bytes(p));
  std::string line, out;
  while (std::getline(in, line))
    if (line.find("wall_seconds") == std::string::npos &&
        line.find("particle_steps_per_second") == std::string::npos &&
        line.find("write_seconds") == std::string::npos)
      out += line + "\n";
  return out;
}

} // namespace

TEST_CASE("silo: no particle lost or duplicated, no overlap at re-insertion", "[silo]") {
  // Full frames every step, so every re-insertion is seen in the frame of its step.
  const int n = 300;
  REQUIRE(run(small_silo(8, n, "", 3000, 1), "conserve") == 0);
  silo::TrajectoryReader in((root / "conserve" / "traj.bin").string());
  silo::Frame f;
  silo::Event e;
  std::vector<std::uint32_t> just_reinserted;
  std::uint64_t full_frames = 0, reinserted = 0, checked = 0;
  int kind;
  double worst = 0.0; // largest overlap of a re-inserted particle, in radii
  while ((kind = in.next(f, e)) != 0) {
    if (kind == 2 && e.kind == silo::Event::Kind::reinserted) {
      just_reinserted = e.ids;
      reinserted += e.ids.size();
      continue;
    }
    if (kind != 1 || f.recording != 1) continue;
    ++full_frames;
    REQUIRE(f.size() == std::size_t(n));
    std::set<std::uint32_t> ids(f.id.begin(), f.id.end());
    REQUIRE(ids.size() == std::size_t(n));
    REQUIRE(*ids.rbegin() == std::uint32_t(n - 1));
    for (auto id : just_reinserted) {
      for (std::size_t k = 0; k < f.size(); ++k) {
        if (f.id[k] == id) continue;
        const double dist = std::hypot(f.x[k] - f.x[id], f.z[k] - f.z[id]);
        worst = std::max(worst, (1e-3 - dist) / 0.5e-3);
      }
      ++checked;
    }
    just_reinserted.clear();
  }
  CHECK(full_frames == 3000);
  CHECK(reinserted > 10);
  CHECK(checked > 10);
  // Re-inserted 2 d above the highest particle: no overlap at all (tolerance 0).
  CHECK(worst <= 0.0);
}

TEST_CASE("silo: the same scene and seed give the same bytes", "[silo][determinism]") {
  // Both runs write into the same folder (the resolved scene in the header names it).
  auto run_into = [&](const std::string& name, const std::string& args = "") {
    fs::remove_all(root / "same");
    REQUIRE(run(small_silo(5, 300), "same", args) == 0);
    fs::remove_all(root / name);
    fs::rename(root / "same", root / name);
  };
  run_into("same_a");
  run_into("same_b");
  const auto a = bytes(root / "same_a" / "traj.bin"), b = bytes(root / "same_b" / "traj.bin");
  CHECK(a == b);
  CHECK(a.size() > 10000);
  // A different seed gives a different run.
  run_into("same_c", "--seed 2");
  CHECK(bytes(root / "same_c" / "traj.bin") != a);
}

TEST_CASE("silo: an interrupted run resumes bitwise identically", "[silo][resume]") {
  fs::remove_all(root / "r");
  REQUIRE(run(small_silo(5, 300), "r") == 0);
  fs::remove_all(root / "whole");
  fs::rename(root / "r", root / "whole");
  // Interrupt during the warm-up (after opening, with particles in flight and contacts with
  // history), then resume in the same folder.
  std::string err;
  CHECK(run(small_silo(5, 300), "r", "--interrupt-at-step 30500", &err) == 4);
  CHECK(err.find("checkpoint") != std::string::npos);
  const std::string cmd = std::string(SILO_RUN_EXE) + " --quiet --resume " + (root / "r").string() +
                          " > /dev/null 2>&1";
  CHECK(WEXITSTATUS(std::system(cmd.c_str())) == 0);
  CHECK(bytes(root / "whole" / "traj.bin") == bytes(root / "r" / "traj.bin"));
  CHECK(bytes(root / "whole" / "log.csv") == bytes(root / "r" / "log.csv"));
  CHECK(summary_without_wall_times(root / "whole" / "summary.json") ==
        summary_without_wall_times(root / "r" / "summary.json"));
}

TEST_CASE("silo: D = 3 d clogs repeatedly and resumes after every arch removal", "[silo][clog]") {
  REQUIRE(run(small_silo(3, 400, "", 150, 1000), "clog") == 0);
  const std::string s = bytes(root / "clog" / "summary.json");
  // Count clogs and check that every avalanche after the first removal is non-empty.
  std::size_t clogs = 0, pos = 0, empty = 0;
  while ((pos = s.find("\"avalanche_size\": ", pos)) != std::string::npos) {
    pos += 18;
    if (std::stoul(s.substr(pos)) == 0) ++empty;
    ++clogs;
  }
  INFO(s.substr(s.find("\"clogs\"")));
  CHECK(clogs >= 3);
  CHECK(empty == 0);
  CHECK(s.find("\"clog_unresolved\": false") != std::string::npos);
  // Each clog is followed by an arch removal and the particles go back to the top.
  silo::TrajectoryReader in((root / "clog" / "traj.bin").string());
  silo::Frame f;
  silo::Event e;
  int kind, onsets = 0, removals = 0;
  while ((kind = in.next(f, e)) != 0) {
    if (kind == 1 && f.recording == 1) { // arch removals lose and duplicate nothing either
      std::set<std::uint32_t> ids(f.id.begin(), f.id.end());
      CHECK(ids.size() == 400);
      CHECK(f.size() == 400);
    }
    if (kind == 2) {
      if (e.kind == silo::Event::Kind::clog_onset) ++onsets;
      if (e.kind == silo::Event::Kind::arch_removed) {
        ++removals;
        CHECK(!e.ids.empty());
      }
    }
  }
  CHECK(onsets == int(clogs));
  CHECK(removals >= onsets);
}

TEST_CASE("silo: a settled packing is reused with another outlet and friction", "[silo][packing]") {
  const auto pack = (root / "packing.bin").string();
  REQUIRE(run(small_silo(5, 300), "pack_a", "--save-packing " + pack) == 0);
  REQUIRE(fs::exists(pack));
  REQUIRE(run(small_silo(5, 300), "pack_b",
              "--from-packing " + pack + " --outlet 8 --friction 0.25") == 0);
  const std::string s = bytes(root / "pack_b" / "summary.json");
  CHECK(s.find("outlet_d = 8.0") != std::string::npos);
  CHECK(s.find("friction = 0.25") != std::string::npos);
  CHECK(s.find("{\"name\": \"fill\", \"steps\": 0") != std::string::npos);
  // A packing of another silo is refused.
  std::string err;
  CHECK(run(small_silo(5, 250), "pack_c", "--from-packing " + pack, &err) == 2);
  CHECK(err.find("silo.particles") != std::string::npos);
}

TEST_CASE("silo: bad input fails before the first step", "[silo][scene]") {
  struct Case {
    std::string name, text, args, says;
  };
  const Case cases[] = {
      {"wide_outlet", small_silo(20, 300), "", "silo.outlet_d = 20"},
      {"too_many", small_silo(5, 1000), "", "this silo takes at most"},
      {"window", small_silo(5, 300, "window_d = 18.0\n"), "", "record.window_d = 18"},
      {"margin", small_silo(5, 300, "roi_margin_d = 9.0\n"), "", "record.roi_margin_d = 9"},
      {"negative", small_silo(5, -5), "", "silo.particles = -5"},
      {"cli_outlet", small_silo(5, 300), "--outlet 25", "silo.outlet_d = 25"},
      {"cli_count", small_silo(5, 300), "--particles 0", "--particles = 0"},
      // A value from the command line is named as such; negative counts are refused, not
      // wrapped; a count past its field's range is refused, not truncated.
      {"cli_named", small_silo(5, 300), "--outlet 25", "(the command line set --outlet 25)"},
      {"cli_negative_seed", small_silo(5, 300), "--seed -1", "--seed = -1: must be an integer"},
      {"cli_steps", small_silo(5, 300), "--steps 10", "--steps: only for an explicit scene"},
      {"cli_friction_inf", small_silo(5, 300), "--friction inf",
       "--friction = inf: must be a finite"},
      {"huge_count", "[silo]\nwidth_d = 20.0\nheight_d = 40.0\nparticles = 4294967496\n", "",
       "silo.particles = 4294967496: must be an integer in [1, 2147483647]"},
      {"trajectory_key", small_silo(5, 300) + "[output]\ntrajectory = \"mine.bin\"\n", "",
       "output.trajectory = 'mine.bin': not for a silo scene"},
      // Checked before the fill and settling, not after.
      {"packing_folder", small_silo(5, 300), "--save-packing /nonexistent_silo_dir/p.bin",
       "--save-packing = /nonexistent_silo_dir/p.bin: cannot be written"},
      {"default_window", small_silo(17, 300), "", "(its default: the outlet width)"},
  };
  for (const auto& c : cases) {
    std::string err;
    const int code = run(c.text, c.name, c.args, &err);
    INFO(c.name << ": " << err);
    CHECK(code == 2);
    CHECK(err.find(c.says) != std::string::npos);
    CHECK_FALSE(fs::exists(root / c.name / "traj.bin"));
  }
}

TEST_CASE("silo: a skin of zero runs (the empty silo's grid before the fill)", "[silo][scene]") {
  // The first grid has no particle: its cell, 2 R + skin, was zero, and framing it never ended.
  fs::create_directories(root);
  const fs::path scene = root / "skin0.toml";
  std::ofstream(scene) << "[silo]\nwidth_d = 20.0\nheight_d = 40.0\nparticles = 100\n"
                       << "[protocol]\nwarmup_steps = 200\n[record]\nconsecutive_frames = 0\n"
                       << "average_frames = 1\n[neighbour]\nskin = 0.0\n";
  const std::string cmd = "timeout 120 " + std::string(SILO_RUN_EXE) + " " + scene.string() +
                          " --quiet --out " + (root / "skin0").string() + " > /dev/null";
  const int status = std::system(cmd.c_str());
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  CHECK(fs::exists(root / "skin0" / "summary.json"));
}
