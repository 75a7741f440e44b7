// `silo_replay traj.bin --export csv` writes exactly what the engine held after each recorded
// step: the numbers read back to the same doubles, frame 0 is the initial state with the
// start-up forces, forces exclude gravity.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>

#include "scratch.hpp"
#include "support.hpp"

using namespace silo;

TEST_CASE("CSV export is lossless and starts with the start-up state", "[replay][export]") {
  namespace fs = std::filesystem;
  const fs::path dir = silo::test::scratch("export");
  fs::create_directories(dir);
  Scene s = load_scene(test::reference_dir() + "/cases/pile_gravity.toml");
  s.steps = 300;
  s.every_steps = 7;
  s.trajectory = (dir / "pile.bin").string();
  REQUIRE(run_scene(s).exit_code == exit_ok);
  const auto frames = test::simulate(s, 7);
  const std::string csv = (dir / "pile.csv").string();
  const int status = std::system(
      (std::string(SILO_REPLAY_EXE) + " " + s.trajectory + " --export csv > " + csv).c_str());
  REQUIRE(WEXITSTATUS(status) == 0);
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  CHECK(line == "step,time,id,x,z,vx,vz,omega,fx,fz,torque");
  std::size_t rows = 0;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::vector<std::string> c;
    while (std::getline(ss, cell, ',')) c.push_back(cell);
    REQUIRE(c.size() == 11);
    const std::size_t f = rows / s.particles.size(), k = rows % s.particles.size();
    const Frame& fr = frames.at(f);
    CHECK(std::stoull(c[0]) == fr.step);
    CHECK(std::strtod(c[1].c_str(), nullptr) == fr.time);
    CHECK(std::stoul(c[2]) == fr.id[k]);
    const double want[8] = {fr.x[k], fr.z[k],  fr.vx[k], fr.vz[k],
                            fr.w[k], fr.fx[k], fr.fz[k], fr.t[k]};
    for (int q = 0; q < 8; ++q) CHECK(std::strtod(c[3 + q].c_str(), nullptr) == want[q]);
    ++rows;
  }
  CHECK(rows == frames.size() * s.particles.size());
  CHECK(frames[0].step == 0);
  CHECK(frames[1].step == 7);
  // Frame 0 carries the start-up forces: gravity excluded, so a particle touching nothing
  // has exactly zero force, and one resting on the floor has a contact force.
  const auto ref = test::read_table(test::reference_dir() + "/cases/pile_gravity.dat");
  for (std::size_t k = 0; k < s.particles.size(); ++k) {
    CHECK(frames[0].fx[k] == Approx(ref[k][7] - ref[k][10] * s.gravity.x).margin(1e-15));
    CHECK(frames[0].fz[k] == Approx(ref[k][8] - ref[k][10] * s.gravity.z).margin(1e-15));
  }
}

TEST_CASE("silo_replay refuses a missing or foreign file with exit code 2", "[replay][export]") {
  namespace fs = std::filesystem;
  const fs::path dir = silo::test::scratch("export");
  fs::create_directories(dir);
  const auto bad = (dir / "not_a_trajectory.bin").string();
  std::ofstream(bad) << "hello, this is not a trajectory";
  const auto empty = (dir / "empty.bin").string();
  std::ofstream(empty).close();
  for (const auto& path : {bad, empty, (dir / "missing.bin").string()}) {
    const int status = std::system(
        (std::string(SILO_REPLAY_EXE) + " " + path + " --export csv > /dev/null 2>&1").c_str());
    CHECK(WEXITSTATUS(status) == 2);
  }
}
