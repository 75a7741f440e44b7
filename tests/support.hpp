#pragma once
// Helpers shared by the tests: run a scene in memory, read committed reference tables.
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <vector>

#include "recorder.hpp"
#include "run.hpp"
#include "scene.hpp"

namespace silo::test {

inline std::string reference_dir() {
  return SILO_REFERENCE_DIR;
}

// Runs a scene without writing a file: frame 0 (start-up forces) and then one frame per
// `every` steps, exactly as run_scene records them.
inline std::vector<Frame> simulate(const Scene& s, std::uint64_t every = 1) {
  World w = make_world(s);
  std::vector<Frame> frames;
  if (w.setup_forces().failed) return frames;
  frames.push_back(capture(w));
  for (std::uint64_t k = 1; k <= s.steps; ++k) {
    if (s.sort_every && k % s.sort_every == 0) w.sort_by_cells();
    if (w.step().failed) break;
    if (k % every == 0) frames.push_back(capture(w));
  }
  return frames;
}

// Whitespace-separated numeric table; lines starting with '#' are comments.
inline std::vector<std::vector<double>> read_table(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream is(line);
    std::vector<double> row;
    double v;
    while (is >> v) row.push_back(v);
    rows.push_back(row);
  }
  return rows;
}

// A whole file as text (empty if it cannot be read).
inline std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Runs a shell command; its exit code (-1 if it did not exit normally).
inline int sh(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A scene given as TOML text (errors name it `name`).
inline Scene scene_from(const std::string& toml, const std::string& name = "test.toml") {
  return parse_scene(toml, name);
}

} // namespace silo::test
