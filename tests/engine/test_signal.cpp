// SIGINT and SIGTERM stop a silo run after the current step with exit code 4, a checkpoint
// written; the trajectory is closed cleanly and reads back.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>

#include "scratch.hpp"
#include "trajectory.hpp"

TEST_CASE("an interrupted run exits with 4 and leaves a readable trajectory", "[signal]") {
  namespace fs = std::filesystem;
  const fs::path dir = silo::test::scratch("signal");
  fs::create_directories(dir);
  for (const char* sig : {"INT", "TERM"}) {
    const fs::path out = dir / sig, traj = out / "traj.bin";
    fs::remove_all(out);
    // The built-in quick silo, which runs far longer than the 1.5 s allowed here.
    const std::string cmd = std::string("timeout --preserve-status -s ") + sig + " 1.5 " +
                            SILO_RUN_EXE + " --quiet --out " + out.string() + " > /dev/null 2>&1";
    const int status = std::system(cmd.c_str());
    CHECK(WEXITSTATUS(status) == 4);
    silo::TrajectoryReader in(traj.string());
    silo::Frame f;
    std::uint64_t frames = 0;
    while (in.next(f)) ++frames;
    CHECK(frames == 0); // still filling: no frame recorded yet, but a clean file
    CHECK(fs::exists(out / "checkpoint.bin"));
  }
}
