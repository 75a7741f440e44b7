// Invalid scenes are refused before anything is written: exit code 2 and one message that
// names the file, the key, the value and what is allowed. Runs the real silo_run binary.
#include <catch2/catch.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

#include "scratch.hpp"

namespace {

const char* good = R"(model = "planar"
[material]
density = 2500.0
youngs_modulus = 5.0e6
poisson_ratio = 0.45
restitution = 0.3
friction = 0.5
[time]
dt = 1.0e-5
steps = 60
[gravity]
g = [0.0, 0.0]
[output]
every_steps = 1
[[particles]]
diameter = 1.0e-3
position = [1.0e-3, 2.0e-3]
velocity = [-0.05, 0.0]
omega = 0.0
[[particles]]
diameter = 1.0e-3
position = [2.1e-3, 2.0e-3]
velocity = [-0.25, 0.0]
omega = 0.0
[[walls]]
type = "plane"
point = [0.0, 0.0]
normal = [1.0, 0.0]
[[walls]]
type = "segment"
from = [0.0, 0.0]
to = [0.022, 0.0]
)";

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  REQUIRE(at != std::string::npos);
  return s.replace(at, from.size(), to);
}

struct Outcome {
  int code;
  std::string err;
  bool wrote;
};

Outcome run(const std::string& toml, const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path dir = silo::test::scratch("bad_scenes");
  fs::create_directories(dir);
  const fs::path scene = dir / (name + ".toml"), traj = dir / (name + ".bin"),
                 err = dir / (name + ".err");
  fs::remove(traj);
  std::ofstream(scene) << toml;
  const std::string cmd = std::string(SILO_RUN_EXE) + " " + scene.string() + " --out " +
                          traj.string() + " > /dev/null 2> " + err.string();
  const int status = std::system(cmd.c_str());
  std::ifstream in(err);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, ss.str(), fs::exists(traj)};
}

} // namespace

TEST_CASE("the example scene of the issue runs", "[scene]") {
  const auto o = run(good, "good");
  INFO(o.err);
  CHECK(o.code == 0);
  CHECK(o.wrote);
}

TEST_CASE("bad scenes are refused with a message naming file, key, value and range", "[scene]") {
  struct Case {
    std::string name, from, to, key, value, allowed;
  };
  const Case cases[] = {
      {"negative_diameter", "diameter = 1.0e-3\nposition = [2.1e-3",
       "diameter = -1.0e-3\nposition = [2.1e-3", "particles[1].diameter", "-0.001", "> 0"},
      {"restitution_low", "restitution = 0.3", "restitution = 0.05", "material.restitution", "0.05",
       "(0.05, 1]"},
      {"restitution_high", "restitution = 0.3", "restitution = 1.2", "material.restitution", "1.2",
       "(0.05, 1]"},
      {"poisson_high", "poisson_ratio = 0.45", "poisson_ratio = 0.6", "material.poisson_ratio",
       "0.6", "[0, 0.5]"},
      {"poisson_negative", "poisson_ratio = 0.45", "poisson_ratio = -0.1", "material.poisson_ratio",
       "-0.1", "[0, 0.5]"},
      {"young_low", "youngs_modulus = 5.0e6", "youngs_modulus = 1.0e5", "material.youngs_modulus",
       "1e+05", ">= 5e+06"},
      {"dt_zero", "dt = 1.0e-5", "dt = 0.0", "time.dt", "0", "> 0"},
      {"dt_negative", "dt = 1.0e-5", "dt = -1.0e-5", "time.dt", "-1e-05", "> 0"},
      {"unknown_key", "friction = 0.5", "friction = 0.5\nfrction = 0.5", "material.frction", "0.5",
       "unknown key"},
      {"unknown_table", "[gravity]", "[gravitation]\nx = 1\n[gravity]", "gravitation", "",
       "unknown key"},
      {"overlap", "position = [2.1e-3, 2.0e-3]", "position = [1.9e-3, 2.0e-3]",
       "particles[0] and particles[1]", "0.0001", "initial_overlap_max"},
      {"normal_not_unit", "normal = [1.0, 0.0]", "normal = [1.0, 1.0]", "walls[0].normal",
       "[ 1.0, 1.0 ]", "unit vector"},
      {"normal_zero", "normal = [1.0, 0.0]", "normal = [0.0, 0.0]", "walls[0].normal",
       "[ 0.0, 0.0 ]", "unit vector"},
      {"segment_empty", "to = [0.022, 0.0]", "to = [0.0, 0.0]", "walls[1].to", "[ 0.0, 0.0 ]",
       "zero length"},
      {"wrong_type", "steps = 60", "steps = \"sixty\"", "time.steps", "sixty", "integer"},
      {"wall_kind", "type = \"segment\"", "type = \"circle\"", "walls[1].type", "circle",
       "\"plane\" or \"segment\""},
      {"not_toml", "steps = 60", "steps = = 60", "", "", "not valid TOML"},
      {"pair_order", "steps = 60", "steps = 60\n[neighbour]\npair_order = \"fast\"",
       "neighbour.pair_order", "fast", "\"auto\", \"list\" or \"memory\""},
      {"omega_nan", "velocity = [-0.25, 0.0]\nomega = 0.0", "velocity = [-0.25, 0.0]\nomega = nan",
       "particles[1].omega", "nan", "must be a finite number"},
      {"friction_inf", "friction = 0.5", "friction = inf", "material.friction", "inf",
       "must be a finite number >= 0"},
      {"steps_float", "steps = 60", "steps = 60.0", "time.steps", "60.0", "must be an integer"},
      {"dir_explicit", "every_steps = 1", "every_steps = 1\ndir = \"out\"", "output.dir", "out",
       "only for a silo scene"},
      {"no_particles", good, "[time]\nsteps = 60\n", "no_particles.toml", "",
       "no particles: an explicit scene lists them"},
  };
  for (const auto& c : cases) {
    const auto o = run(replace(good, c.from, c.to), c.name);
    INFO(c.name << ": exit " << o.code << ", message: " << o.err);
    CHECK(o.code == 2);
    CHECK_FALSE(o.wrote);
    CHECK(o.err.find(c.name + ".toml") != std::string::npos);
    CHECK(o.err.find(c.key) != std::string::npos);
    CHECK(o.err.find(c.value) != std::string::npos);
    CHECK(o.err.find(c.allowed) != std::string::npos);
    // One message, one line.
    CHECK(std::count(o.err.begin(), o.err.end(), '\n') == 1);
  }
}

TEST_CASE("bad command lines exit with 2", "[scene]") {
  CHECK(WEXITSTATUS(std::system(
            (std::string(SILO_RUN_EXE) + " --no-such-option 2> /dev/null").c_str())) == 2);
  CHECK(WEXITSTATUS(std::system((std::string(SILO_RUN_EXE) + " --dt -1 2> /dev/null").c_str())) ==
        2);
  CHECK(WEXITSTATUS(std::system(
            (std::string(SILO_RUN_EXE) + " /no/such/scene.toml 2> /dev/null").c_str())) == 2);
  // The silo's options on an explicit scene, and counts below their range: refused, not
  // ignored or wrapped.
  namespace fs = std::filesystem;
  const fs::path dir = silo::test::scratch("bad_scenes"), scene = dir / "cli.toml";
  fs::create_directories(dir);
  std::ofstream(scene) << good;
  for (const char* args :
       {"--outlet 3", "--seed 2", "--particles 10", "--steps -1", "--every -1"}) {
    const fs::path traj = dir / "cli.bin";
    fs::remove(traj);
    const std::string cmd = std::string(SILO_RUN_EXE) + " " + scene.string() + " " + args +
                            " --out " + traj.string() + " > /dev/null 2>&1";
    INFO(args);
    CHECK(WEXITSTATUS(std::system(cmd.c_str())) == 2);
    CHECK_FALSE(fs::exists(traj));
  }
}
