// silo_replay: reads trajectories. Without --export it analyses them (SPEC section 5: replay.json,
// CSVs and plots per run, a sweep table and fits over several runs; --snapshot pictures);
// `info` describes a file; --export writes its frames as CSV, LAMMPS dump text (OVITO) or VTK
// PolyData with a .pvd time index (ParaView).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "analysis.hpp"
#include "report.hpp"
#include "trajectory.hpp"

namespace {

namespace fs = std::filesystem;
enum : int { exit_ok = 0, exit_unexpected = 1, exit_invalid_input = 2 };

struct Usage : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Shortest decimal that reads back to the same double (std::to_chars round trip).
void put(std::string& line, double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  line.append(buf, r.ptr);
}

std::FILE* create(const fs::path& p) {
  std::FILE* f = std::fopen(p.string().c_str(), "w");
  if (!f) throw Usage(p.string() + ": cannot create the output file");
  return f;
}

// An export's files, written as NAME.partial and renamed over NAME only once the whole export
// has succeeded: a failed export (a damaged chunk half-way) leaves the files of an earlier one
// as they were, and removes its own.
class Staged {
public:
  std::FILE* create(const fs::path& p) {
    std::FILE* f = ::create(partial(p));
    files_.push_back(p);
    return f;
  }
  void commit() {
    for (const auto& p : files_) fs::rename(partial(p), p);
    files_.clear();
  }
  ~Staged() {
    std::error_code ec;
    for (const auto& p : files_) fs::remove(partial(p), ec);
  }

private:
  static fs::path partial(const fs::path& p) { return p.string() + ".partial"; }
  std::vector<fs::path> files_;
};

struct Selection {
  std::optional<std::uint32_t> recording;
  std::uint64_t first = 0, last = UINT64_MAX; // frame indices [first, last)
};

Selection select(const silo::TrajectoryReader& in, const std::string& path,
                 const std::string& recording, const std::string& frames) {
  Selection s;
  const auto& recs = in.header().recordings;
  if (!recording.empty()) {
    auto it = std::find_if(recs.begin(), recs.end(), [&](auto& r) { return r.name == recording; });
    if (it == recs.end()) {
      std::string list;
      for (const auto& r : recs) list += (list.empty() ? "" : ", ") + r.name;
      throw Usage(path + ": --recording " + recording + ": no such recording; it has: " + list);
    }
    s.recording = std::uint32_t(it - recs.begin());
  }
  if (!frames.empty()) {
    if (!s.recording && recs.size() == 1) s.recording = 0;
    if (!s.recording)
      throw Usage("--frames " + frames +
                  ": this file has several recordings; name one with "
                  "--recording");
    const auto colon = frames.find(':');
    auto num = [&](const std::string& t, std::uint64_t def) -> std::uint64_t {
      if (t.empty()) return def;
      std::uint64_t v = 0;
      auto r = std::from_chars(t.data(), t.data() + t.size(), v);
      if (r.ec != std::errc() || r.ptr != t.data() + t.size())
        throw Usage("--frames " + frames + ": expected A:B, frame indices (either may be omitted)");
      return v;
    };
    if (colon == std::string::npos) throw Usage("--frames " + frames + ": expected A:B");
    s.first = num(frames.substr(0, colon), 0);
    s.last = num(frames.substr(colon + 1), UINT64_MAX);
    if (s.last <= s.first) throw Usage("--frames " + frames + ": B must be larger than A");
    const std::uint64_t n = in.frame_count(*s.recording);
    if (s.first >= n)
      throw Usage("--frames " + frames + ": the recording " + recs[*s.recording].name + " has " +
                  std::to_string(n) + " frames (0:" + std::to_string(n) + ")");
    if (s.last != UINT64_MAX && s.last > n)
      std::fprintf(stderr, "silo_replay: note: --frames %s: the recording %s ends at frame %llu\n",
                   frames.c_str(), recs[*s.recording].name.c_str(), (unsigned long long)n);
  }
  return s;
}

// Calls fn(frame) for every selected frame, streaming with bounded memory.
template <class Fn> void for_frames(silo::TrajectoryReader& in, const Selection& s, Fn fn) {
  silo::Frame f;
  std::uint64_t index = s.first;
  if (s.recording && s.first > 0) {
    if (!in.frame_at(*s.recording, s.first, f)) return;
    fn(f);
    ++index;
  }
  while (index < s.last && in.next(f)) {
    if (s.recording && f.recording != *s.recording) continue;
    fn(f);
    if (s.recording) ++index;
  }
}

// A quasi-2D (version 4) file: its frames carry y, vy, the x and z spins (and fy, the x and z
// torques).
bool spatial(const silo::TrajectoryReader& in) {
  return in.header().model == "quasi2d";
}

void export_csv(silo::TrajectoryReader& in, const Selection& sel, std::FILE* out) {
  // Quasi2d: the 3-D columns after the planar ones, so that the planar columns keep their
  // places (omega and torque are the y components in both).
  const bool q2d = spatial(in);
  std::fputs(q2d ? "step,time,id,x,z,vx,vz,omega,fx,fz,torque,y,vy,omega_x,omega_z,fy,torque_x,"
                   "torque_z\n"
                 : "step,time,id,x,z,vx,vz,omega,fx,fz,torque\n",
             out);
  std::string line;
  for_frames(in, sel, [&](const silo::Frame& f) {
    const bool forces = !f.fx.empty();
    for (std::size_t k = 0; k < f.size(); ++k) {
      line = std::to_string(f.step);
      line += ',';
      put(line, f.time);
      line += ',';
      line += std::to_string(f.id[k]);
      for (double v : {f.x[k], f.z[k], f.vx[k], f.vz[k], f.w[k]}) line += ',', put(line, v);
      if (forces)
        for (double v : {f.fx[k], f.fz[k], f.t[k]}) line += ',', put(line, v);
      else
        line += ",,,";
      if (q2d) {
        for (double v : {f.y[k], f.vy[k], f.wx[k], f.wz[k]}) line += ',', put(line, v);
        if (forces)
          for (double v : {f.fy[k], f.tx[k], f.tz[k]}) line += ',', put(line, v);
        else
          line += ",,,";
      }
      line += '\n';
      std::fwrite(line.data(), 1, line.size(), out);
    }
  });
}

void export_lammps(silo::TrajectoryReader& in, const Selection& sel, const fs::path& dir) {
  // One multi-frame dump, radius and velocity columns for OVITO. Planar: y = 0 and the y spin
  // (and torque) only; quasi2d: the real y components and all three spins (and torques).
  Staged staged;
  std::FILE* out = staged.create(dir / "traj.lammpstrj");
  const auto& radius = in.header().radius;
  const bool q2d = spatial(in);
  std::string line;
  for_frames(in, sel, [&](const silo::Frame& f) {
    double x0 = 0, x1 = 0, y0 = 0, y1 = 0, z0 = 0, z1 = 0, rmax = 0;
    for (std::size_t k = 0; k < f.size(); ++k) {
      x0 = k ? std::min(x0, f.x[k]) : f.x[k], x1 = k ? std::max(x1, f.x[k]) : f.x[k];
      z0 = k ? std::min(z0, f.z[k]) : f.z[k], z1 = k ? std::max(z1, f.z[k]) : f.z[k];
      if (q2d) y0 = k ? std::min(y0, f.y[k]) : f.y[k], y1 = k ? std::max(y1, f.y[k]) : f.y[k];
      if (f.id[k] < radius.size()) rmax = std::max(rmax, radius[f.id[k]]);
    }
    std::fprintf(out, "ITEM: TIMESTEP\n%llu\nITEM: NUMBER OF ATOMS\n%zu\n",
                 (unsigned long long)f.step, f.size());
    std::fprintf(out, "ITEM: BOX BOUNDS ff ff ff\n%.17g %.17g\n%.17g %.17g\n%.17g %.17g\n",
                 x0 - rmax, x1 + rmax, y0 - rmax, y1 + rmax, z0 - rmax, z1 + rmax);
    const bool forces = !f.fx.empty();
    if (q2d)
      std::fprintf(out, "ITEM: ATOMS id type x y z vx vy vz radius omegax omegay omegaz%s\n",
                   forces ? " fx fy fz tqx tqy tqz" : "");
    else
      std::fprintf(out, "ITEM: ATOMS id type x y z vx vy vz radius omegay%s\n",
                   forces ? " fx fy fz tqy" : "");
    for (std::size_t k = 0; k < f.size(); ++k) {
      line = std::to_string(f.id[k] + 1) + " 1 "; // LAMMPS ids start at 1
      if (q2d) {
        for (double v : {f.x[k], f.y[k], f.z[k], f.vx[k], f.vy[k], f.vz[k]})
          put(line, v), line += ' ';
        put(line, f.id[k] < radius.size() ? radius[f.id[k]] : 0.0);
        for (double v : {f.wx[k], f.w[k], f.wz[k]}) line += ' ', put(line, v);
        if (forces)
          for (double v : {f.fx[k], f.fy[k], f.fz[k], f.tx[k], f.t[k], f.tz[k]})
            line += ' ', put(line, v);
        line += '\n';
        std::fwrite(line.data(), 1, line.size(), out);
        continue;
      }
      put(line, f.x[k]), line += " 0 ", put(line, f.z[k]), line += ' ';
      put(line, f.vx[k]), line += " 0 ", put(line, f.vz[k]), line += ' ';
      put(line, f.id[k] < radius.size() ? radius[f.id[k]] : 0.0), line += ' ', put(line, f.w[k]);
      if (forces)
        line += ' ', put(line, f.fx[k]), line += " 0 ", put(line, f.fz[k]), line += ' ',
            put(line, f.t[k]);
      line += '\n';
      std::fwrite(line.data(), 1, line.size(), out);
    }
  });
  std::fclose(out);
  staged.commit();
}

void export_vtk(silo::TrajectoryReader& in, const Selection& sel, const fs::path& dir) {
  const auto& radius = in.header().radius;
  const bool q2d = spatial(in);
  Staged staged;
  std::FILE* pvd = staged.create(dir / "traj.pvd");
  std::fputs("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" "
             "byte_order=\"LittleEndian\">\n<Collection>\n",
             pvd);
  auto frame_name = [](std::uint64_t k) {
    char name[64];
    std::snprintf(name, sizeof name, "frame_%06llu.vtp", (unsigned long long)k);
    return std::string(name);
  };
  std::uint64_t n = 0;
  std::string s;
  for_frames(in, sel, [&](const silo::Frame& f) {
    const std::string name = frame_name(n++);
    std::FILE* out = staged.create(dir / name);
    std::fprintf(out,
                 "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" "
                 "byte_order=\"LittleEndian\">\n<PolyData>\n<Piece NumberOfPoints=\"%zu\" "
                 "NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" "
                 "NumberOfPolys=\"0\">\n",
                 f.size());
    auto array = [&](const char* type, const char* nm, int comps, auto value) {
      s = "<DataArray type=\"";
      s += type;
      s += "\"";
      if (nm) s += std::string(" Name=\"") + nm + "\"";
      s += " NumberOfComponents=\"" + std::to_string(comps) + "\" format=\"ascii\">\n";
      for (std::size_t k = 0; k < f.size(); ++k) {
        for (int c = 0; c < comps; ++c) put(s, value(k, c)), s += ' ';
        s += '\n';
      }
      s += "</DataArray>\n";
      std::fwrite(s.data(), 1, s.size(), out);
    };
    // Planar: y components 0, the y spin and torque as scalars; quasi2d: 3-D points and
    // vectors (omega and torque too).
    std::fputs("<Points>\n", out);
    array("Float64", nullptr, 3, [&](std::size_t k, int c) {
      return c == 0 ? f.x[k] : c == 1 ? (q2d ? f.y[k] : 0.0) : f.z[k];
    });
    std::fputs("</Points>\n<PointData Scalars=\"radius\" Vectors=\"velocity\">\n", out);
    array("UInt32", "id", 1, [&](std::size_t k, int) { return double(f.id[k]); });
    array("Float64", "radius", 1,
          [&](std::size_t k, int) { return f.id[k] < radius.size() ? radius[f.id[k]] : 0.0; });
    array("Float64", "velocity", 3, [&](std::size_t k, int c) {
      return c == 0 ? f.vx[k] : c == 1 ? (q2d ? f.vy[k] : 0.0) : f.vz[k];
    });
    if (q2d)
      array("Float64", "omega", 3, [&](std::size_t k, int c) {
        return c == 0 ? f.wx[k] : c == 1 ? f.w[k] : f.wz[k];
      });
    else
      array("Float64", "omega_y", 1, [&](std::size_t k, int) { return f.w[k]; });
    if (!f.fx.empty()) {
      array("Float64", "force", 3, [&](std::size_t k, int c) {
        return c == 0 ? f.fx[k] : c == 1 ? (q2d ? f.fy[k] : 0.0) : f.fz[k];
      });
      if (q2d)
        array("Float64", "torque", 3, [&](std::size_t k, int c) {
          return c == 0 ? f.tx[k] : c == 1 ? f.t[k] : f.tz[k];
        });
      else
        array("Float64", "torque_y", 1, [&](std::size_t k, int) { return f.t[k]; });
    }
    std::fputs("</PointData>\n</Piece>\n</PolyData>\n</VTKFile>\n", out);
    std::fclose(out);
    s.clear();
    put(s, f.time);
    std::fprintf(pvd, "<DataSet timestep=\"%s\" group=\"\" part=\"0\" file=\"%s\"/>\n", s.c_str(),
                 name.c_str());
  });
  std::fputs("</Collection>\n</VTKFile>\n", pvd);
  std::fclose(pvd);
  staged.commit();
  // The frames of an earlier, longer export, which the index no longer names.
  while (fs::remove(dir / frame_name(n))) ++n;
}

void info(silo::TrajectoryReader& in, const std::string& path) {
  const auto& h = in.header();
  std::printf("%s: silo trajectory, format version %u, %llu bytes%s\n", path.c_str(), h.version,
              (unsigned long long)in.file_bytes(),
              in.truncation().empty() ? "" : (", " + in.truncation()).c_str());
  std::printf("model %s, %u particles, dt = %g s\n", silo::describe_model(h).c_str(), h.particles,
              h.dt);
  const auto& q = h.precision;
  if (q.lossless())
    std::printf("precision: lossless (every bit of every double)\n");
  else
    std::printf("precision: quanta position %g m, velocity %g m/s, omega %g rad/s, force %g N, "
                "torque %g N m\n",
                q.position, q.velocity, q.omega, q.force, q.torque);
  std::map<int, std::uint64_t> events;
  std::vector<std::uint64_t> pf(h.recordings.size(), 0);
  std::vector<std::uint64_t> s0(h.recordings.size(), UINT64_MAX), s1(h.recordings.size(), 0);
  silo::Frame f;
  silo::Event e;
  int kind;
  while ((kind = in.next(f, e)) != 0) {
    if (kind == 2) {
      ++events[int(e.kind)];
      continue;
    }
    pf[f.recording] += f.size();
    s0[f.recording] = std::min(s0[f.recording], f.step);
    s1[f.recording] = std::max(s1[f.recording], f.step);
  }
  std::uint64_t stored = 0, raw = 0, frames_total = 0, pf_total = 0;
  for (const auto& c : in.chunks()) stored += c.stored_bytes, raw += c.raw_bytes;
  std::printf("recordings:\n");
  for (std::size_t r = 0; r < h.recordings.size(); ++r) {
    const auto n = in.frame_count(std::uint32_t(r));
    frames_total += n, pf_total += pf[r];
    if (n)
      std::printf("  %-12s %llu frames, steps %llu..%llu (t = %.6g..%.6g s), %llu particle-frames, "
                  "forces %s\n",
                  h.recordings[r].name.c_str(), (unsigned long long)n, (unsigned long long)s0[r],
                  (unsigned long long)s1[r], s0[r] * h.dt, s1[r] * h.dt, (unsigned long long)pf[r],
                  h.recordings[r].forces ? "yes" : "no");
    else
      std::printf("  %-12s no frames\n", h.recordings[r].name.c_str());
  }
  const char* names[] = {"",           "outlet opened", "re-inserted", "arch removed",
                         "clog onset", "exited"};
  std::printf("events:");
  for (auto [k, n] : events) std::printf(" %s %llu;", names[k], (unsigned long long)n);
  std::printf("%s\n", events.empty() ? " none" : "");
  std::printf("chunks: %zu, %llu bytes stored, %llu bytes decoded (%.3g : 1)", in.chunks().size(),
              (unsigned long long)stored, (unsigned long long)raw,
              stored ? double(raw) / stored : 0.0);
  if (pf_total) std::printf(", %.3g bytes per particle-frame", double(stored) / double(pf_total));
  std::printf("\nscene:\n%s", h.scene_toml.c_str());
}

} // namespace

namespace {

silo::Results analyse(const std::string& path, const silo::AnalysisOptions& opt) {
  silo::TrajectoryReader in(path);
  if (!in.truncation().empty())
    std::fprintf(stderr, "silo_replay: warning: %s: %s; analysing what is complete\n", path.c_str(),
                 in.truncation().c_str());
  if (auto why = silo::analysis_precheck(in, opt); !why.empty()) throw Usage(path + ": " + why);
  silo::Analysis a(in.header(), opt);
  silo::Frame f;
  silo::Event e;
  int kind;
  while ((kind = in.next(f, e)) != 0) {
    if (kind == 1)
      a.add(f);
    else
      a.add(e);
  }
  try {
    return a.finish();
  } catch (const silo::ReplayError& err) {
    throw Usage(path + ": " + err.what());
  }
}

// The run's Janssen profile (janssen.csv, written by silo_run beside the trajectory), plotted.
void janssen(const fs::path& run_dir, const fs::path& out, std::vector<std::string>& plots) {
  const fs::path src = run_dir / "janssen.csv";
  if (!fs::exists(src)) return;
  if (fs::weakly_canonical(src) != fs::weakly_canonical(out / "janssen.csv"))
    fs::copy_file(src, out / "janssen.csv", fs::copy_options::overwrite_existing);
  silo::write_plot(out, "janssen",
                   "set xlabel 'height of the contact [d]'\nset ylabel 'horizontal wall force per "
                   "1 d bin [N]'\nplot 'janssen.csv' skip 1 using 1:2 with lines title 'left "
                   "wall', '' skip 1 using 1:3 with lines title 'right wall'");
  plots.push_back("janssen");
}

} // namespace

int main(int argc, char** argv) {
  CLI::App app{"silo_replay: analyses and reads silo trajectories.\n"
               "  silo_replay traj.bin [--window D] [--out DIR]      analyse one run\n"
               "  silo_replay runs/*/traj.bin [--out DIR]            analyse a sweep\n"
               "  silo_replay traj.bin --snapshot STEP [--out DIR]   pictures of one frame\n"
               "  silo_replay info traj.bin\n"
               "  silo_replay traj.bin --export csv|lammps|vtk [--recording NAME] [--frames A:B] "
               "[--out DIR]"};
  std::vector<std::string> args;
  std::string format, out_dir, recording, frames;
  silo::AnalysisOptions opt;
  std::int64_t snapshot = 0; // signed: a negative step is refused, not wrapped
  bool no_plots = false;
  app.add_option("command_or_trajectories", args,
                 "`info` and a trajectory, or the trajectories to analyse or export")
      ->required();
  app.add_option("--window", opt.window_d,
                 "side D of the square window above the outlet, in particle diameters "
                 "(default: the scene's outlet)")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            double d = 0;
            const auto r = std::from_chars(v.data(), v.data() + v.size(), d);
            if (r.ec != std::errc() || r.ptr != v.data() + v.size() || !(d > 0) ||
                !std::isfinite(d))
              return "--window = " + v + ": must be a finite number > 0 (particle diameters)";
            return {};
          },
          "D > 0"));
  app.add_option("--subsample", opt.subsample,
                 "analyse every K-th consecutive frame (to measure what a coarser stride misses)")
      ->check(CLI::Range(std::uint64_t(1), std::uint64_t(1000000)));
  app.add_flag("--allow-coarse-stride", opt.allow_coarse_stride,
               "analyse even when most contacts last a single frame");
  auto* snap = app.add_option("--snapshot", snapshot,
                              "pictures of the silo and the outlet region at the recorded frame "
                              "nearest this step");
  app.add_flag("--no-plots", no_plots, "write the data and the gnuplot scripts, draw nothing");
  app.add_option("--export", format, "write the frames in this format")
      ->check(CLI::IsMember({"csv", "lammps", "vtk"}));
  app.add_option("--recording", recording, "only this recording (default: all)");
  app.add_option("--frames", frames, "only frames A (inclusive) to B (exclusive) of the recording");
  app.add_option("--out", out_dir,
                 "output folder (analysis: default beside the trajectory; CSV export: standard "
                 "output when absent)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? exit_ok : exit_invalid_input;
  }
  try {
    const std::string first = args.front();
    // The options of one mode, refused in another rather than ignored.
    const bool window = app.count("--window") > 0, subsample = app.count("--subsample") > 0;
    const bool analysis_only = window || subsample || opt.allow_coarse_stride || no_plots;
    if (first == "info" && (analysis_only || *snap || !format.empty() || !out_dir.empty()))
      throw Usage("info takes a trajectory and no options");
    if (!format.empty() && (analysis_only || *snap))
      throw Usage("--export takes --recording, --frames and --out only (not --window, "
                  "--subsample, --allow-coarse-stride, --no-plots or --snapshot)");
    if (*snap && (window || subsample || opt.allow_coarse_stride))
      throw Usage("--snapshot takes --out and --no-plots only (not --window, --subsample or "
                  "--allow-coarse-stride)");
    for (std::size_t k = first == "info" ? 1 : 0; k < args.size(); ++k)
      if (fs::is_directory(args[k]))
        throw Usage(args[k] + ": a folder; give its trajectory (" +
                    (fs::path(args[k]) / "traj.bin").string() + ")");
    if (first == "info") {
      if (args.size() < 2) throw Usage("info: which trajectory? silo_replay info traj.bin");
      if (args.size() > 2) throw Usage("info: one trajectory at a time");
      silo::TrajectoryReader in(args[1]);
      if (!in.truncation().empty())
        std::fprintf(stderr, "silo_replay: warning: %s: %s\n", args[1].c_str(),
                     in.truncation().c_str());
      info(in, args[1]);
      return exit_ok;
    }
    if (!format.empty()) {
      if (args.size() > 1) throw Usage("--export: one trajectory at a time");
      silo::TrajectoryReader in(first);
      if (!in.truncation().empty())
        std::fprintf(stderr, "silo_replay: warning: %s: %s; exporting what is complete\n",
                     first.c_str(), in.truncation().c_str());
      const Selection sel = select(in, first, recording, frames);
      if (format != "csv" && out_dir.empty())
        throw Usage("--export " + format + " needs --out DIR");
      if (!out_dir.empty()) fs::create_directories(out_dir);
      if (format == "csv") {
        Staged staged;
        std::FILE* out = out_dir.empty() ? stdout : staged.create(fs::path(out_dir) / "traj.csv");
        export_csv(in, sel, out);
        if (out != stdout) std::fclose(out), staged.commit();
      } else if (format == "lammps") {
        export_lammps(in, sel, out_dir);
      } else {
        export_vtk(in, sel, out_dir);
      }
      return exit_ok;
    }
    if (!recording.empty() || !frames.empty())
      throw Usage("--recording and --frames go with --export");
    auto beside = [](const std::string& p) {
      const fs::path d = fs::path(p).parent_path();
      return d.empty() ? fs::path(".") : d;
    };
    if (*snap) {
      if (args.size() > 1) throw Usage("--snapshot: one trajectory at a time");
      if (snapshot < 0)
        throw Usage("--snapshot = " + std::to_string(snapshot) + ": must be a step >= 0");
      silo::TrajectoryReader in(first);
      try {
        silo::write_snapshot(in, std::uint64_t(snapshot),
                             out_dir.empty() ? beside(first) : fs::path(out_dir), !no_plots);
      } catch (const silo::ReplayError& e) {
        throw Usage(first + ": " + e.what());
      }
      return exit_ok;
    }
    // Each run's folder: beside its trajectory, or in --out (a sweep: --out/<the trajectory's
    // folder>). Two runs may not share one.
    std::vector<fs::path> dirs;
    for (const auto& path : args) {
      fs::path dir = out_dir.empty() ? beside(path) : fs::path(out_dir);
      if (args.size() > 1 && !out_dir.empty()) dir /= fs::absolute(path).parent_path().filename();
      for (std::size_t k = 0; k < dirs.size(); ++k)
        if (fs::weakly_canonical(dirs[k]) == fs::weakly_canonical(dir))
          throw Usage(args[k] + " and " + path + " would both write their analysis in " +
                      dir.string() + " (a sweep names each run's folder after the folder of its " +
                      "trajectory): give them folders of different names");
      dirs.push_back(dir);
    }
    // Every run analysed before anything is written: a damaged trajectory in a sweep stops it
    // with the outputs of earlier analyses as they were.
    std::vector<silo::Results> runs;
    for (const auto& path : args) runs.push_back(analyse(path, opt));
    for (std::size_t k = 1; k < runs.size(); ++k)
      if (runs[k].g.model != runs[0].g.model)
        throw Usage(args[0] + " is " + runs[0].g.model + ", " + args[k] + " " + runs[k].g.model +
                    ": a sweep fits the runs of one model; analyse them as two sweeps");
    for (std::size_t k = 0; k < args.size(); ++k) {
      const auto& path = args[k];
      auto plots = silo::write_run(runs[k], path, dirs[k]);
      janssen(beside(path), dirs[k], plots);
      if (!no_plots) silo::draw_plots(dirs[k], plots);
      silo::print_headline(runs[k], path);
      std::printf("  outputs: %s\n", (dirs[k] / "replay.json").string().c_str());
    }
    if (runs.size() > 1) {
      fs::path dir = out_dir.empty() ? beside(args.front()).parent_path() : fs::path(out_dir);
      if (dir.empty()) dir = ".";
      silo::write_sweep(runs, args, dir, !no_plots);
      std::printf("sweep of %zu runs: %s and %s\n", runs.size(),
                  (dir / "sweep.csv").string().c_str(), (dir / "sweep.json").string().c_str());
    }
    return exit_ok;
  } catch (const Usage& e) {
    std::fprintf(stderr, "silo_replay: %s\n", e.what());
    return exit_invalid_input;
  } catch (const silo::TrajectoryError& e) {
    std::fprintf(stderr, "silo_replay: %s\n", e.what());
    return exit_invalid_input;
  } catch (const silo::ReplayError& e) {
    std::fprintf(stderr, "silo_replay: %s\n", e.what());
    return exit_invalid_input;
  } catch (const fs::filesystem_error& e) { // an output folder that cannot be made
    std::fprintf(stderr, "silo_replay: %s\n", e.what());
    return exit_invalid_input;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "silo_replay: unexpected failure: %s\n", e.what());
    return exit_unexpected;
  }
}
