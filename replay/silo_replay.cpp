// silo_replay: reads trajectories. This version exports them: --export csv.
#include <algorithm>
#include <charconv>
#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

#include "trajectory.hpp"

namespace {

enum : int { exit_ok = 0, exit_unexpected = 1, exit_invalid_input = 2 };

// Shortest decimal that reads back to the same double (std::to_chars round trip).
void put(std::string& line, double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  line.append(buf, r.ptr);
}

void export_csv(const std::string& path, const std::string& recording, std::FILE* out) {
  silo::TrajectoryReader in(path);
  const auto& names = in.header().recordings;
  std::uint32_t want = 0;
  bool all = recording.empty();
  if (!all) {
    const auto it = std::find(names.begin(), names.end(), recording);
    if (it == names.end()) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      throw silo::TrajectoryError(path + ": no recording named '" + recording + "'; it has: " + list);
    }
    want = std::uint32_t(it - names.begin());
  }
  std::fputs("step,time,id,x,z,vx,vz,omega,fx,fz,torque\n", out);
  silo::Frame f;
  std::string line;
  while (in.next(f)) {
    if (!all && f.recording != want) continue;
    for (std::size_t k = 0; k < f.size(); ++k) {
      line = std::to_string(f.step);
      line += ',';
      put(line, f.time);
      line += ',';
      line += std::to_string(f.id[k]);
      for (double v : {f.x[k], f.z[k], f.vx[k], f.vz[k], f.w[k], f.fx[k], f.fz[k], f.t[k]}) {
        line += ',';
        put(line, v);
      }
      line += '\n';
      std::fwrite(line.data(), 1, line.size(), out);
    }
  }
}

} // namespace

int main(int argc, char** argv) {
  CLI::App app{"silo_replay: analyses and exports silo trajectories"};
  std::string traj, format, out_path;
  app.add_option("trajectory", traj, "trajectory file written by silo_run")->required();
  app.add_option("--export", format, "write the frames in this format")
      ->check(CLI::IsMember({"csv"}))
      ->required();
  app.add_option("--out", out_path, "output file (default: standard output)");
  std::string recording;
  app.add_option("--recording", recording, "export only this recording (default: all)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? exit_ok : exit_invalid_input;
  }
  std::FILE* out = stdout;
  try {
    if (!out_path.empty()) {
      out = std::fopen(out_path.c_str(), "w");
      if (!out) {
        std::fprintf(stderr, "silo_replay: %s: cannot create the output file\n", out_path.c_str());
        return exit_invalid_input;
      }
    }
    export_csv(traj, recording, out);
    if (out != stdout) std::fclose(out);
    return exit_ok;
  } catch (const silo::TrajectoryError& e) {
    if (out != stdout) std::fclose(out);
    std::fprintf(stderr, "silo_replay: %s\n", e.what());
    return exit_invalid_input;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "silo_replay: unexpected failure: %s\n", e.what());
    return exit_unexpected;
  }
}
