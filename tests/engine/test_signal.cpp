// SIGINT and SIGTERM stop a run after the current step with exit code 4; the trajectory is
// closed cleanly and every frame in it reads back.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>

#include "trajectory.hpp"

TEST_CASE("an interrupted run exits with 4 and leaves a readable trajectory", "[signal]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "silo_signal";
  fs::create_directories(dir);
  for (const char* sig : {"INT", "TERM"}) {
    const fs::path traj = dir / (std::string(sig) + ".bin");
    fs::remove(traj);
    // The built-in scene with far more steps than 0.5 s allows.
    const std::string cmd = std::string("timeout --preserve-status -s ") + sig + " 0.5 " +
                            SILO_RUN_EXE + " --steps 100000000 --every 100 --out " + traj.string() +
                            " > /dev/null 2>&1";
    const int status = std::system(cmd.c_str());
    CHECK(WEXITSTATUS(status) == 4);
    silo::TrajectoryReader in(traj.string());
    silo::Frame f;
    std::uint64_t frames = 0;
    while (in.next(f)) ++frames;
    CHECK(frames >= 1);
  }
}
