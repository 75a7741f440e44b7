// `silo_replay info` and the LAMMPS, VTK and CSV exports of a real silo run, parsed back:
// LAMMPS dump text as OVITO reads it, VTK PolyData by its schema (counts, arrays, the .pvd
// index), CSV with --recording and --frames.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

#include "trajectory.hpp"

#include "support.hpp"

namespace fs = std::filesystem;

using silo::test::sh;
using silo::test::slurp;

namespace {

const fs::path dir = fs::temp_directory_path() / "silo_exports";

// A small silo run, once per test process (each test case runs in its own process under
// ctest, possibly in parallel: each gets its own folder).
const fs::path& silo_run() {
  static const fs::path out = [] {
    fs::create_directories(dir);
    const auto scene = dir / ("scene_" + std::to_string(getpid()) + ".toml");
    std::ofstream(scene)
        << "[silo]\nwidth_d = 20.0\nheight_d = 40.0\noutlet_d = 5.0\nparticles = 300\n"
           "[protocol]\nwarmup_steps = 2000\nfill_batches = 3\n[record]\n"
           "consecutive_frames = 50\naverage_frames = 5\naverage_every_steps = 100\n";
    const auto o = dir / ("run_" + std::to_string(getpid()));
    fs::remove_all(o);
    REQUIRE(sh(std::string(SILO_RUN_EXE) + " " + scene.string() + " --quiet --out " + o.string() +
               " > /dev/null") == 0);
    return o;
  }();
  return out;
}

} // namespace

TEST_CASE("silo_replay info describes the file", "[replay][info]") {
  const auto traj = silo_run() / "traj.bin";
  const auto out = dir / "info.txt";
  REQUIRE(sh(std::string(SILO_REPLAY_EXE) + " info " + traj.string() + " > " + out.string()) == 0);
  const std::string s = slurp(out);
  CHECK(s.find("format version 3") != std::string::npos);
  CHECK(s.find("consecutive  50 frames") != std::string::npos);
  CHECK(s.find("averages     5 frames") != std::string::npos);
  CHECK(s.find("precision: quanta position") != std::string::npos);
  CHECK(s.find("outlet opened 1") != std::string::npos);
  CHECK(s.find("bytes per particle-frame") != std::string::npos);
  CHECK(s.find("[silo]") != std::string::npos);
}

TEST_CASE("LAMMPS dump export parses as OVITO reads it", "[replay][export]") {
  const auto traj = silo_run() / "traj.bin";
  const auto out = dir / "lammps";
  fs::remove_all(out);
  REQUIRE(sh(std::string(SILO_REPLAY_EXE) + " " + traj.string() +
             " --export lammps --recording averages --out " + out.string()) == 0);
  std::ifstream in(out / "traj.lammpstrj");
  std::string line;
  int frames = 0;
  silo::TrajectoryReader r(traj.string());
  while (std::getline(in, line)) {
    REQUIRE(line == "ITEM: TIMESTEP");
    std::uint64_t step;
    in >> step;
    std::getline(in, line);
    std::getline(in, line);
    REQUIRE(line == "ITEM: NUMBER OF ATOMS");
    std::size_t n;
    in >> n;
    std::getline(in, line);
    std::getline(in, line);
    REQUIRE(line.rfind("ITEM: BOX BOUNDS", 0) == 0);
    double lo, hi;
    for (int k = 0; k < 3; ++k) {
      in >> lo >> hi;
      CHECK(lo <= hi);
    }
    std::getline(in, line);
    std::getline(in, line);
    REQUIRE(line == "ITEM: ATOMS id type x y z vx vy vz radius omegay fx fy fz tqy");
    silo::Frame f;
    REQUIRE(r.frame_at(1, frames, f));
    CHECK(f.step == step);
    REQUIRE(n == f.size());
    for (std::size_t k = 0; k < n; ++k) {
      double v[14];
      for (double& x : v) in >> x;
      CHECK(v[0] == f.id[k] + 1);
      CHECK(v[2] == f.x[k]);
      CHECK(v[4] == f.z[k]);
      CHECK(v[8] == 0.5e-3);
      CHECK(v[9] == f.w[k]);
    }
    std::getline(in, line);
    ++frames;
  }
  CHECK(frames == 5);
}

TEST_CASE("VTK export: a .vtp per frame and a .pvd time index, by schema", "[replay][export]") {
  const auto traj = silo_run() / "traj.bin";
  const auto out = dir / "vtk";
  fs::remove_all(out);
  REQUIRE(sh(std::string(SILO_REPLAY_EXE) + " " + traj.string() +
             " --export vtk --recording consecutive --frames 10:20 --out " + out.string()) == 0);
  const std::string pvd = slurp(out / "traj.pvd");
  std::regex ds(
      "<DataSet timestep=\"([^\"]+)\" group=\"\" part=\"0\" file=\"(frame_\\d{6}\\.vtp)\"/>");
  int n = 0;
  silo::TrajectoryReader r(traj.string());
  for (auto it = std::sregex_iterator(pvd.begin(), pvd.end(), ds); it != std::sregex_iterator();
       ++it, ++n) {
    silo::Frame f;
    REQUIRE(r.frame_at(0, 10 + n, f));
    CHECK(std::stod((*it)[1]) == f.time);
    const std::string vtp = slurp(out / (*it)[2].str());
    CHECK(vtp.rfind("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\"", 0) == 0);
    CHECK(vtp.find("NumberOfPoints=\"" + std::to_string(f.size()) + "\"") != std::string::npos);
    // Every array holds n x components numbers.
    std::regex arr("<DataArray type=\"\\w+\"(?: Name=\"(\\w+)\")? NumberOfComponents=\"(\\d)\" "
                   "format=\"ascii\">\\n([^<]*)</DataArray>");
    int arrays = 0;
    for (auto a = std::sregex_iterator(vtp.begin(), vtp.end(), arr); a != std::sregex_iterator();
         ++a, ++arrays) {
      std::istringstream vals((*a)[3].str());
      std::size_t count = 0;
      double v;
      while (vals >> v) ++count;
      CHECK(count == f.size() * std::stoul((*a)[2]));
    }
    CHECK(arrays == 5); // points, id, radius, velocity, omega_y (no forces in this recording)
    CHECK(vtp.find("</VTKFile>") != std::string::npos);
  }
  CHECK(n == 10);
}

TEST_CASE("CSV export selects recordings and frames", "[replay][export]") {
  const auto traj = silo_run() / "traj.bin";
  const auto out = dir / "sel.csv";
  REQUIRE(sh(std::string(SILO_REPLAY_EXE) + " " + traj.string() +
             " --export csv --recording averages --frames 1:3 > " + out.string()) == 0);
  std::ifstream in(out);
  std::string line;
  std::getline(in, line);
  std::set<std::string> steps;
  std::size_t rows = 0;
  while (std::getline(in, line)) steps.insert(line.substr(0, line.find(','))), ++rows;
  CHECK(steps.size() == 2);
  CHECK(rows == 600);
  CHECK(sh(std::string(SILO_REPLAY_EXE) + " " + traj.string() +
           " --export csv --frames 1:3 > /dev/null 2>&1") == 2);
  CHECK(sh(std::string(SILO_REPLAY_EXE) + " " + traj.string() +
           " --export csv --recording nope > /dev/null 2>&1") == 2);
  CHECK(sh(std::string(SILO_REPLAY_EXE) + " " + traj.string() + " --export vtk > /dev/null 2>&1") ==
        2);
}
