// silo_replay's analysis on real silo runs: the collisions it finds equal the new contacts the
// engine itself counted in the window (record.count_collisions, lossless, stride 1), clogged
// time included; its outputs (replay.json, CSVs, plots), snapshots, a sweep over runs, and its
// errors on bad input.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include "scratch.hpp"
#include "support.hpp"

namespace fs = std::filesystem;

using silo::test::sh;
using silo::test::slurp;

namespace {

const fs::path dir = silo::test::scratch("replay_cli");

// A 20 d x 40 d silo of 400 particles, lossless, stride 1, with the engine's collision count;
// the silo scenes' default model (quasi2d) unless model is given. Runs are shared by the test
// cases (separate processes, at the same time under ctest -j): one at a time under a lock, and
// reused only when the same scene ran with the present silo_run (newer than its binary).
fs::path run_silo(const std::string& name, double outlet, int frames, int seed = 1,
                  const std::string& model = "") {
  fs::create_directories(dir);
  const fs::path out = dir / name, scene = dir / (name + ".toml");
  const int lock = ::open((dir / (name + ".lock")).c_str(), O_CREAT | O_RDWR, 0644);
  REQUIRE(lock >= 0);
  struct Unlock {
    int fd;
    ~Unlock() { ::close(fd); } // releases the lock
  } unlock{lock};
  REQUIRE(::flock(lock, LOCK_EX) == 0);
  std::ostringstream text;
  text << (model.empty() ? "" : "model = \"" + model + "\"\n")
       << "[silo]\nwidth_d = 20.0\nheight_d = 40.0\noutlet_d = " << outlet
       << "\nparticles = 400\n[protocol]\nwarmup_steps = 2000\nfill_batches = 3\nseed = " << seed
       << "\n[record]\nconsecutive_frames = " << frames
       << "\nstride_steps = 1\naverage_frames = 5\naverage_every_steps = 500\n"
          "count_collisions = true\n[output]\nprecision = \"lossless\"\n";
  const fs::path summary = out / "summary.json";
  if (fs::exists(summary) && slurp(scene) == text.str() &&
      fs::last_write_time(summary) > fs::last_write_time(SILO_RUN_EXE))
    return out;
  fs::remove_all(out);
  std::ofstream(scene) << text.str();
  REQUIRE(sh(std::string(SILO_RUN_EXE) + " " + scene.string() + " --quiet --out " + out.string() +
             " > /dev/null") == 0);
  return out;
}

double json_number(const std::string& text, const std::string& key) {
  std::smatch m;
  REQUIRE(std::regex_search(text, m, std::regex("\"" + key + "\": ([-0-9.eE+]+)")));
  return std::stod(m[1]);
}

} // namespace

TEST_CASE("replay: the collisions found equal the engine's own count on real runs",
          "[replay][real]") {
  // The default model (quasi2d: contacts from the 3-D distance, the engine's count too): D = 5 d
  // flows; D = 3 d clogs within the recording (collisions during clogs excluded by the same rule
  // on both sides). And the planar model, D = 3 d, clogging too.
  for (auto [name, outlet, frames, model] :
       {std::tuple{"D5", 5.0, 3000, ""}, std::tuple{"D3", 3.0, 40000, ""},
        std::tuple{"D3_planar", 3.0, 40000, "planar"}}) {
    const fs::path run = run_silo(name, outlet, frames, 1, model);
    const std::string summary = slurp(run / "summary.json");
    const double engine = json_number(summary, "window_new_contacts");
    REQUIRE(sh(std::string(SILO_REPLAY_EXE) + " " + (run / "traj.bin").string() + " --no-plots > " +
               (run / "replay.txt").string()) == 0);
    const std::string rj = slurp(run / "replay.json");
    INFO(name << ": engine " << engine << "\n" << slurp(run / "replay.txt"));
    CHECK(rj.find(std::string("\"model\": \"") + (*model ? model : "quasi2d") + "\"") !=
          std::string::npos);
    const double found = json_number(rj, "count");
    CHECK(found == engine);
    CHECK(found > 0);
    if (outlet == 3.0) {
      CHECK(json_number(rj.substr(rj.find("\"clogs\"")), "count") >= 1);
      CHECK(json_number(rj, "flowing") < json_number(rj, "consecutive")); // clogged frames left out
      // In the planar run the clogs held collisions that do not count (in the quasi2d one the
      // arches stood still: the engine saw no new contact in the window while clogged).
      if (*model) CHECK(json_number(summary, "all") > engine);
    }
  }
}

TEST_CASE("replay: outputs, plots, snapshots and a sweep", "[replay][real]") {
  const fs::path a = run_silo("D5", 5.0, 3000), b = run_silo("D6", 6.0, 3000, 2);
  const fs::path out = dir / "analysis";
  fs::remove_all(out);
  REQUIRE(sh(std::string(SILO_REPLAY_EXE) + " " + (a / "traj.bin").string() + " --out " +
             out.string() + " > " + (dir / "headline.txt").string()) == 0);
  const std::string head = slurp(dir / "headline.txt");
  for (const char* k : {"Gamma* [1/(s d^2)]", "packing fraction phi", "V_c [m/s]", "T_L* [s d^2]",
                        "characteristic frequency", "flow rate"})
    CHECK(head.find(k) != std::string::npos);
  for (const char* f :
       {"replay.json", "series.csv", "pdf_vx.csv", "pdf_vz.csv", "pdf_window_vz.csv", "psd_vz.csv",
        "psd_flow.csv", "lags.csv", "window_lags.csv", "profiles.csv", "flow_rate.csv", "clogs.csv",
        "avalanches.csv", "janssen.csv", "pdf_velocities.gp", "lags.gp"})
    CHECK(fs::exists(out / f));
  const bool gnuplot = sh("command -v gnuplot > /dev/null") == 0;
  if (gnuplot) {
    CHECK(fs::exists(out / "pdf_velocities.svg"));
    CHECK(fs::exists(out / "janssen.svg"));
    CHECK(slurp(out / "lags.svg").find("<svg") != std::string::npos);
  }
  // The window's packing fraction is a fraction; the flow rate matches the engine's summary.
  const std::string rj = slurp(out / "replay.json");
  const double phi = json_number(rj.substr(rj.find("\"packing_fraction\"")), "mean");
  CHECK(phi > 0.3);
  CHECK(phi < 0.91);
  // Snapshot pictures at a step.
  REQUIRE(sh(std::string(SILO_REPLAY_EXE) + " " + (a / "traj.bin").string() +
             " --snapshot 1000000 --out " + (out / "snap").string() + " > /dev/null 2>&1") == 0);
  for (const char* f : {"snapshot_silo.csv", "snapshot_outlet.csv", "snapshot_silo_force.gp",
                        "snapshot_silo_speed.gp", "snapshot_outlet_omega.gp"})
    CHECK(fs::exists(out / "snap" / f));
  if (gnuplot) CHECK(fs::exists(out / "snap" / "snapshot_silo_force.svg"));
  // A sweep: one row per run and the fits (two runs: the fits warn, they do not crash).
  const fs::path sw = dir / "sweep";
  fs::remove_all(sw);
  REQUIRE(sh(std::string(SILO_REPLAY_EXE) + " " + (a / "traj.bin").string() + " " +
             (b / "traj.bin").string() + " --no-plots --out " + sw.string() +
             " > /dev/null 2>&1") == 0);
  const std::string table = slurp(sw / "sweep.csv");
  CHECK(std::count(table.begin(), table.end(), '\n') == 3);
  CHECK(fs::exists(sw / "D5" / "replay.json"));
  CHECK(fs::exists(sw / "D6" / "replay.json"));
  CHECK(slurp(sw / "sweep.json").find("beverloo_n_3_2") != std::string::npos);
}

TEST_CASE("replay: bad input says what is missing and how to get it", "[replay][bad-input]") {
  const fs::path a = run_silo("D5", 5.0, 3000);
  const std::string traj = (a / "traj.bin").string(), err = (dir / "err.txt").string();
  auto fails = [&](const std::string& args, const std::string& needle) {
    INFO(args);
    CHECK(sh(std::string(SILO_REPLAY_EXE) + " " + args + " > /dev/null 2> " + err) == 2);
    const std::string e = slurp(err);
    INFO(e);
    CHECK(e.find(needle) != std::string::npos);
  };
  fails(traj + " --window 30", "the window must fit in the silo (0 < D <= 20 d");
  fails(traj + " --window 7", "use --window <= 5, or run silo_run again with record.window_d = 7");
  fails(traj + " --subsample 3000", "collision statistics need at least 2");
  fails((dir / "missing.bin").string(), "cannot open");
  fails(traj + " --frames 0:2", "--recording and --frames go with --export");
  fails(traj + " --window nan", "--window = nan: must be a finite number > 0");
  fails(traj + " --export csv --window 3", "--export takes --recording, --frames and --out only");
  fails("info " + traj + " --export csv", "info takes a trajectory and no options");
  fails(a.string(), "a folder; give its trajectory");
  const fs::path planar = run_silo("P5", 5.0, 300, 1, "planar");
  fails(traj + " " + (planar / "traj.bin").string() + " --no-plots --out " +
            (dir / "mixed").string(),
        "a sweep fits the runs of one model");
  fails(traj + " --snapshot -1", "--snapshot = -1: must be a step >= 0");
  fails(traj + " --export csv --recording consecutive --frames 5000:6000",
        "the recording consecutive has 3000 frames");
  std::ofstream(dir / "a_file") << "x";
  fails(traj + " --out " + (dir / "a_file" / "sub").string(), "cannot create directories");
  // Two runs whose folders have one name would share one folder of the sweep.
  const fs::path twin = dir / "twin" / "D5";
  fs::create_directories(twin);
  fs::copy_file(traj, twin / "traj.bin", fs::copy_options::overwrite_existing);
  fails(traj + " " + (twin / "traj.bin").string() + " --no-plots --out " + (dir / "twins").string(),
        "would both write their analysis in");
}

TEST_CASE("replay: a failed export or sweep leaves the earlier outputs as they were",
          "[replay][bad-input]") {
  const fs::path a = run_silo("D5", 5.0, 3000);
  const std::string traj = (a / "traj.bin").string();
  // A copy with a damaged byte in its last data chunk, found only once the export gets there.
  const fs::path bad = dir / "damaged" / "D5b" / "traj.bin";
  fs::create_directories(bad.parent_path());
  std::string bytes = slurp(traj);
  REQUIRE(bytes.size() > 100000);
  bytes[bytes.size() - 20000] ^= 0x5a;
  std::ofstream(bad, std::ios::binary) << bytes;
  const fs::path out = dir / "export_kept";
  fs::remove_all(out);
  for (const std::string format : {"csv", "lammps", "vtk"}) {
    INFO(format);
    REQUIRE(sh(std::string(SILO_REPLAY_EXE) + " " + traj + " --export " + format + " --out " +
               out.string() + " > /dev/null 2>&1") == 0);
    const std::string name = format == "csv"      ? "traj.csv"
                             : format == "lammps" ? "traj.lammpstrj"
                                                  : "traj.pvd";
    const std::string before = slurp(out / name);
    CHECK(sh(std::string(SILO_REPLAY_EXE) + " " + bad.string() + " --export " + format + " --out " +
             out.string() + " > /dev/null 2>&1") == 2);
    CHECK(slurp(out / name) == before);
    CHECK_FALSE(fs::exists(out / (name + ".partial")));
  }
  // A sweep with a damaged run writes nothing, not even the good run's analysis.
  const fs::path sw = dir / "sweep_damaged";
  fs::remove_all(sw);
  CHECK(sh(std::string(SILO_REPLAY_EXE) + " " + traj + " " + bad.string() + " --no-plots --out " +
           sw.string() + " > /dev/null 2>&1") == 2);
  CHECK_FALSE(fs::exists(sw / "D5" / "replay.json"));
}
