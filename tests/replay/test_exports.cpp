// `silo_replay info` and the LAMMPS, VTK and CSV exports of real silo runs (the default
// quasi-2D model and the planar one), parsed back: LAMMPS dump text as OVITO reads it, VTK
// PolyData by its schema (counts, arrays, the .pvd index), CSV with --recording and --frames
// and the quasi-2D model's columns.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

#include "trajectory.hpp"

#include "scratch.hpp"
#include "support.hpp"

namespace fs = std::filesystem;

using silo::test::sh;
using silo::test::slurp;

namespace {

const fs::path dir = silo::test::scratch("exports");

// A small silo run of the model ("quasi2d", the silo scenes' default, or "planar"), once per
// test process and model (each test case runs in its own process under ctest, possibly in
// parallel: each gets its own folder).
fs::path silo_run(const std::string& model = "quasi2d") {
  static std::map<std::string, fs::path> done;
  if (auto it = done.find(model); it != done.end()) return it->second;
  fs::create_directories(dir);
  const std::string tag = model + "_" + std::to_string(getpid());
  const auto scene = dir / ("scene_" + tag + ".toml");
  std::ofstream(scene)
      << (model == "planar" ? "model = \"planar\"\n" : "")
      << "[silo]\nwidth_d = 20.0\nheight_d = 40.0\noutlet_d = 5.0\nparticles = 300\n"
         "[protocol]\nwarmup_steps = 2000\nfill_batches = 3\n[record]\n"
         "consecutive_frames = 50\naverage_frames = 5\naverage_every_steps = 100\n";
  const auto o = dir / ("run_" + tag);
  fs::remove_all(o);
  REQUIRE(sh(std::string(SILO_RUN_EXE) + " " + scene.string() + " --quiet --out " + o.string() +
             " > /dev/null") == 0);
  return done[model] = o;
}

// The comma-separated fields of a line, empty ones included.
std::vector<std::string> fields(const std::string& line) {
  std::vector<std::string> c(1);
  for (char ch : line)
    if (ch == ',')
      c.emplace_back();
    else
      c.back().push_back(ch);
  return c;
}

} // namespace

TEST_CASE("silo_replay info describes the file", "[replay][info]") {
  // A silo scene is quasi2d unless it says otherwise: format version 4, its depth (depth_d =
  // 1.1 by default, in silo.diameter = 1 mm).
  const auto out = dir / ("info_" + std::to_string(getpid()) + ".txt");
  REQUIRE(sh(std::string(SILO_REPLAY_EXE) + " info " + (silo_run("planar") / "traj.bin").string() +
             " > " + out.string()) == 0);
  const std::string planar = slurp(out);
  CHECK(planar.find("format version 3") != std::string::npos);
  CHECK(planar.find("\nmodel planar, 300 particles, dt = ") != std::string::npos);
  const auto traj = silo_run() / "traj.bin";
  REQUIRE(sh(std::string(SILO_REPLAY_EXE) + " info " + traj.string() + " > " + out.string()) == 0);
  const std::string s = slurp(out);
  CHECK(s.find("format version 4") != std::string::npos);
  CHECK(s.find("\nmodel quasi2d, depth 1.1 d = 0.0011 m, 300 particles, dt = ") !=
        std::string::npos);
  CHECK(s.find("consecutive  50 frames") != std::string::npos);
  CHECK(s.find("averages     5 frames") != std::string::npos);
  CHECK(s.find("precision: quanta position") != std::string::npos);
  CHECK(s.find("outlet opened 1") != std::string::npos);
  CHECK(s.find("bytes per particle-frame") != std::string::npos);
  CHECK(s.find("[silo]") != std::string::npos);
}

TEST_CASE("LAMMPS dump export parses as OVITO reads it", "[replay][export]") {
  for (const std::string model : {"quasi2d", "planar"}) {
    INFO(model);
    const bool q2d = model == "quasi2d";
    const auto traj = silo_run(model) / "traj.bin";
    const auto out = dir / ("lammps_" + model + "_" + std::to_string(getpid()));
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
      // Quasi2d: the real y components and all three spins and torques; planar: y = 0.
      REQUIRE(line == (q2d ? "ITEM: ATOMS id type x y z vx vy vz radius omegax omegay omegaz fx fy "
                             "fz tqx tqy tqz"
                           : "ITEM: ATOMS id type x y z vx vy vz radius omegay fx fy fz tqy"));
      silo::Frame f;
      REQUIRE(r.frame_at(1, frames, f));
      CHECK(f.step == step);
      REQUIRE(n == f.size());
      std::size_t off_plane = 0;
      for (std::size_t k = 0; k < n; ++k) {
        double v[18];
        for (int c = 0; c < (q2d ? 18 : 14); ++c) in >> v[c];
        CHECK(v[0] == f.id[k] + 1);
        CHECK(v[2] == f.x[k]);
        CHECK(v[4] == f.z[k]);
        CHECK(v[5] == f.vx[k]);
        CHECK(v[7] == f.vz[k]);
        CHECK(v[8] == 0.5e-3);
        if (q2d) {
          const double want[] = {f.y[k],  f.vy[k], f.wx[k], f.w[k], f.wz[k], f.fx[k],
                                 f.fy[k], f.fz[k], f.tx[k], f.t[k], f.tz[k]};
          const int col[] = {3, 6, 9, 10, 11, 12, 13, 14, 15, 16, 17};
          for (int c = 0; c < 11; ++c) CHECK(v[col[c]] == want[c]);
          off_plane += f.y[k] != 0.0;
        } else {
          CHECK(v[3] == 0.0);
          CHECK(v[6] == 0.0);
          CHECK(v[9] == f.w[k]);
          CHECK(v[10] == f.fx[k]);
          CHECK(v[13] == f.t[k]);
        }
      }
      if (q2d) CHECK(off_plane > 0); // the spheres are not all on the mid-plane
      std::getline(in, line);
      ++frames;
    }
    CHECK(frames == 5);
  }
}

TEST_CASE("VTK export: a .vtp per frame and a .pvd time index, by schema", "[replay][export]") {
  // The default (quasi2d) run: 3-D points, velocity and omega vectors.
  const auto traj = silo_run() / "traj.bin";
  const auto out = dir / ("vtk_" + std::to_string(getpid()));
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
    std::vector<std::string> names;
    for (auto a = std::sregex_iterator(vtp.begin(), vtp.end(), arr); a != std::sregex_iterator();
         ++a, ++arrays) {
      std::istringstream vals((*a)[3].str());
      std::vector<double> v;
      for (double x; vals >> x;) v.push_back(x);
      CHECK(v.size() == f.size() * std::stoul((*a)[2]));
      names.push_back((*a)[1]);
      // The points (no name) and the velocity: x, y, z of each particle.
      if (v.size() == 3 * f.size() && (names.back().empty() || names.back() == "velocity"))
        for (std::size_t k = 0; k < f.size(); ++k) {
          const bool pos = names.back().empty();
          CHECK(v[3 * k] == (pos ? f.x[k] : f.vx[k]));
          CHECK(v[3 * k + 1] == (pos ? f.y[k] : f.vy[k]));
          CHECK(v[3 * k + 2] == (pos ? f.z[k] : f.vz[k]));
        }
    }
    // Points, id, radius, velocity, omega (no forces in this recording).
    CHECK(names == std::vector<std::string>{"", "id", "radius", "velocity", "omega"});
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

TEST_CASE("CSV export of a quasi2d run has the 3-D columns", "[replay][export][quasi2d]") {
  // After the planar columns (which keep their places): y, vy, the x and z spins, and fy and the
  // x and z torques (empty where the recording stores no forces), each the stored double.
  const auto traj = silo_run() / "traj.bin";
  const auto out = dir / ("q2d_" + std::to_string(getpid()) + ".csv");
  silo::TrajectoryReader r(traj.string());
  for (const std::string rec : {"averages", "consecutive"}) {
    INFO(rec);
    REQUIRE(sh(std::string(SILO_REPLAY_EXE) + " " + traj.string() + " --export csv --recording " +
               rec + " --frames 2:3 > " + out.string()) == 0);
    silo::Frame f;
    REQUIRE(r.frame_at(rec == "averages" ? 1 : 0, 2, f));
    const bool forces = rec == "averages";
    std::ifstream in(out);
    std::string line;
    std::getline(in, line);
    CHECK(line == "step,time,id,x,z,vx,vz,omega,fx,fz,torque,y,vy,omega_x,omega_z,fy,torque_x,"
                  "torque_z");
    std::size_t k = 0, off_plane = 0;
    for (; std::getline(in, line); ++k) {
      const auto c = fields(line);
      REQUIRE(c.size() == 18);
      REQUIRE(k < f.size());
      CHECK(std::stoul(c[2]) == f.id[k]);
      auto val = [&](int col) { return std::strtod(c[std::size_t(col)].c_str(), nullptr); };
      CHECK(val(3) == f.x[k]);
      CHECK(val(11) == f.y[k]);
      CHECK(val(12) == f.vy[k]);
      CHECK(val(13) == f.wx[k]);
      CHECK(val(14) == f.wz[k]);
      off_plane += f.y[k] != 0.0;
      if (forces) {
        CHECK(val(15) == f.fy[k]);
        CHECK(val(16) == f.tx[k]);
        CHECK(val(17) == f.tz[k]);
      } else {
        for (int col : {8, 9, 10, 15, 16, 17}) CHECK(c[std::size_t(col)].empty());
      }
    }
    CHECK(k == f.size());
    CHECK(off_plane > 0);
  }
  // A planar run keeps the planar columns only.
  REQUIRE(sh(std::string(SILO_REPLAY_EXE) + " " + (silo_run("planar") / "traj.bin").string() +
             " --export csv --recording averages --frames 0:1 > " + out.string()) == 0);
  std::ifstream in(out);
  std::string line;
  std::getline(in, line);
  CHECK(line == "step,time,id,x,z,vx,vz,omega,fx,fz,torque");
  std::getline(in, line);
  CHECK(fields(line).size() == 11);
}
