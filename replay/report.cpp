#include "report.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <numbers>
#include <sstream>

namespace silo {

namespace fs = std::filesystem;

namespace {

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string quote(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\')
      o += '\\', o += c;
    else if (c == '\n')
      o += "\\n";
    else
      o += c;
  }
  return o + "\"";
}

// A small JSON object builder: keys in insertion order, nested objects indented.
struct Json {
  struct Value {
    std::string text;            // a rendered scalar or array
    std::shared_ptr<Json> child; // or an object
  };
  std::vector<std::pair<std::string, Value>> kv;
  Json& add(const std::string& k, double v) { return kv.push_back({k, {num(v), {}}}), *this; }
  Json& add(const std::string& k, const std::string& v) {
    return kv.push_back({k, {quote(v), {}}}), *this;
  }
  Json& add(const std::string& k, const Json& v) {
    return kv.push_back({k, {"", std::make_shared<Json>(v)}}), *this;
  }
  Json& raw(const std::string& k, const std::string& v) {
    return kv.push_back({k, {v, {}}}), *this;
  }
  std::string str(int indent = 0) const {
    const std::string pad(2 * (indent + 1), ' '), end(2 * indent, ' ');
    std::string o = "{\n";
    for (std::size_t k = 0; k < kv.size(); ++k) {
      const auto& v = kv[k].second;
      o += pad + quote(kv[k].first) + ": " + (v.child ? v.child->str(indent + 1) : v.text) +
           (k + 1 < kv.size() ? ",\n" : "\n");
    }
    return o + end + "}";
  }
};

std::string array(const std::vector<double>& v) {
  std::string o = "[";
  for (std::size_t k = 0; k < v.size(); ++k) o += (k ? ", " : "") + num(v[k]);
  return o + "]";
}
std::string array(const std::vector<std::string>& v) {
  std::string o = "[";
  for (std::size_t k = 0; k < v.size(); ++k) o += (k ? ", " : "") + quote(v[k]);
  return o + "]";
}

Json estimate(const Estimate& e, const char* unit_key) {
  Json j;
  j.add(unit_key, e.mean).add("stderr", e.stderr_).add("samples", double(e.samples));
  j.add("block_length", double(e.block)).add("blocks", double(e.blocks));
  return j;
}

Json pdf_json(const VelocityPdf& p) {
  Json j;
  j.add("samples", p.m.n).add("mean", p.m.mean).add("sd", p.m.sd).add("sd_stderr", p.err.sd);
  j.add("skewness", p.m.skewness).add("skewness_stderr", p.err.skewness);
  j.add("excess_kurtosis", p.m.kurtosis).add("excess_kurtosis_stderr", p.err.kurtosis);
  j.add("error_batches", double(p.err.batches));
  return j;
}

Json spectrum_json(const Spectrum& s, const Peak& p) {
  Json j;
  j.add("resolution_hz", s.df).add("segment_samples", double(s.segment));
  j.add("segments", double(s.segments)).add("window", std::string("hann, half overlap"));
  j.add("characteristic_frequency_hz", p.found ? p.frequency : NAN);
  j.add("largest_peak_hz", p.frequency).add("largest_peak_ratio", p.ratio);
  j.add("peak_threshold", p.threshold);
  return j;
}

Json fit_json(const FitResult& f, const std::vector<std::string>& names) {
  Json j;
  for (std::size_t k = 0; k < names.size() && k < f.p.size(); ++k)
    j.add(names[k], f.p[k]).add(names[k] + "_stderr", f.err[k]);
  j.add("chi2", f.chi2).add("dof", double(f.dof)).add("errors_scaled", f.scaled ? 1.0 : 0.0);
  j.add("warning", f.warning);
  return j;
}

Curve pdf_curve(const VelocityPdf& p) {
  Curve c;
  c.columns = {"v_over_sd", "density", "counts", "unit_gaussian"};
  for (std::size_t b = 0; b < p.h.counts.size(); ++b) {
    const double x = 0.5 * (p.h.edges[b] + p.h.edges[b + 1]);
    c.rows.push_back({x, p.h.density[b], p.h.counts[b],
                      std::exp(-0.5 * x * x) / std::sqrt(2 * std::numbers::pi)});
  }
  return c;
}

Curve psd_curve(const Spectrum& s) {
  Curve c;
  c.columns = {"frequency_hz", "psd"};
  for (std::size_t k = 1; k < s.psd.size(); ++k) c.rows.push_back({s.frequency[k], s.psd[k]});
  return c;
}

Curve lag_curve(const Histogram& h, const FitResult& f, double from) {
  Curve c;
  c.columns = {"lag_lo_s", "lag_hi_s", "lag_s", "density_per_s", "counts", "fit"};
  for (std::size_t b = 0; b < h.counts.size(); ++b) {
    const double x = std::sqrt(h.edges[b] * h.edges[b + 1]);
    const double fitv = f.p.size() == 2 && std::isfinite(f.p[0]) && h.edges[b] >= from
                            ? std::pow(10.0, f.p[0] + f.p[1] * std::log10(x))
                            : NAN;
    c.rows.push_back({h.edges[b], h.edges[b + 1], x, h.density[b], h.counts[b], fitv});
  }
  return c;
}

const char* plot_head =
    "reset\nset terminal svg size 820,560 dynamic enhanced font 'Helvetica,14'\n"
    "set datafile separator ','\nset datafile missing 'nan'\n"
    "set grid\nset key top right\n";

} // namespace

void write_csv(const fs::path& p, const Curve& c) {
  std::FILE* f = std::fopen(p.string().c_str(), "w");
  if (!f) throw ReplayError(p.string() + ": cannot create the output file");
  std::string line;
  for (std::size_t k = 0; k < c.columns.size(); ++k) line += (k ? "," : "") + c.columns[k];
  line += '\n';
  std::fputs(line.c_str(), f);
  for (const auto& row : c.rows) {
    line.clear();
    for (std::size_t k = 0; k < row.size(); ++k) {
      if (k) line += ',';
      line += std::isfinite(row[k]) ? num(row[k]) : "nan";
    }
    line += '\n';
    std::fputs(line.c_str(), f);
  }
  if (std::fclose(f) != 0) throw ReplayError(p.string() + ": writing failed");
}

void write_plot(const fs::path& dir, const std::string& name, const std::string& body) {
  std::ofstream o(dir / (name + ".gp"));
  o << plot_head << "set output '" << name << ".svg'\n" << body << "\n";
  if (!o) throw ReplayError((dir / (name + ".gp")).string() + ": cannot write the plot script");
}

bool draw_plots(const fs::path& dir, const std::vector<std::string>& names) {
  if (names.empty()) return true;
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) {
    std::fprintf(stderr,
                 "silo_replay: warning: gnuplot not found (Debian package gnuplot-nox): the "
                 "plots were not drawn; their scripts and data are in %s (cd there and run "
                 "gnuplot NAME.gp)\n",
                 dir.string().c_str());
    return false;
  }
  // One gnuplot per script: a script that fails (a curve with nothing to draw) leaves the others
  // drawn; its picture of an earlier analysis is removed, so that none stands beside new data.
  std::string failed;
  fs::remove(dir / "gnuplot.log");
  for (const auto& n : names) {
    fs::remove(dir / (n + ".svg"));
    const std::string cmd = "cd '" + dir.string() + "' && gnuplot '" + n + ".gp' 2>>gnuplot.log";
    if (std::system(cmd.c_str()) != 0) failed += (failed.empty() ? "" : ", ") + n;
  }
  if (!failed.empty()) {
    std::fprintf(stderr, "silo_replay: warning: gnuplot could not draw %s; see %s\n",
                 failed.c_str(), (dir / "gnuplot.log").string().c_str());
    return false;
  }
  fs::remove(dir / "gnuplot.log");
  return true;
}

std::vector<std::string> write_run(const Results& r, const std::string& trajectory,
                                   const fs::path& dir) {
  fs::create_directories(dir);
  const auto& g = r.g;
  Json j;
  j.add("trajectory", trajectory).add("version", std::string("0.1.0"));
  Json scene;
  scene.add("diameter_m", g.d).add("width_d", g.width / g.d).add("height_d", g.height / g.d);
  scene.add("outlet_d", g.outlet / g.d).add("particles", double(g.particles));
  scene.add("friction", g.mu).add("restitution", g.restitution).add("seed", double(g.seed));
  scene.add("dt_s", g.dt).add("density_kg_m3", g.density).add("model", g.model);
  if (g.quasi2d()) scene.add("depth_d", g.depth_d);
  j.add("scene", scene);
  Json win;
  win.add("side_d", r.window_d).add("side_m", r.window).add("x0_m", r.x0).add("x1_m", r.x1);
  win.add("z0_m", 0.0).add("z1_m", r.window);
  j.add("window", win);
  Json fr;
  fr.add("consecutive", double(r.frames)).add("flowing", double(r.frames_flowing));
  fr.add("stride_steps", double(r.stride_steps)).add("interval_s", r.frame_dt);
  fr.add("gaps", double(r.gaps)).add("flowing_seconds", r.flowing_seconds);
  j.add("frames", fr);
  Json c;
  c.add("count", double(r.collisions));
  c.add("gamma_per_s", r.gamma.mean).add("gamma_stderr", r.gamma.stderr_);
  c.add("block_frames", double(r.gamma.block));
  c.add("gamma_per_s_d2", r.gamma_per_d2).add("gamma_per_s_d2_stderr", r.gamma_per_d2_err);
  c.add("gamma_per_s_mm2", r.gamma_per_mm2).add("gamma_per_s_mm2_stderr", r.gamma_per_mm2_err);
  c.add("gamma_star_per_s_d2", r.gamma_star).add("gamma_star_per_s_d2_stderr", r.gamma_star_err);
  c.add("gamma_star_per_s_mm2", r.gamma_star_mm)
      .add("gamma_star_per_s_mm2_stderr", r.gamma_star_mm_err);
  c.add("single_frame_fraction", r.single_frame_fraction);
  c.add("contacts_ended", double(r.contacts_ended));
  j.add("collisions", c);
  j.add("packing_fraction", estimate(r.phi, "mean"));
  Json vc = estimate(r.vc, "vc_m_s");
  vc.add("particle_samples", double(r.vc_samples));
  j.add("exit_velocity", vc);
  j.add("window_mean_vz", estimate(r.vz_window, "mean_m_s"));
  j.add("granular_temperature", estimate(r.temperature, "mean_m2_s2"));
  Json pdfs;
  pdfs.add("vx", pdf_json(r.pdf_vx)).add("vz_minus_window_mean", pdf_json(r.pdf_vz));
  pdfs.add("window_mean_vz", pdf_json(r.pdf_vmean));
  if (g.quasi2d()) pdfs.add("vy", pdf_json(r.pdf_vy));
  j.add("velocity_pdfs", pdfs);
  Json sp;
  sp.add("frames", double(r.spectrum_frames));
  sp.add("window_mean_vz", spectrum_json(r.psd_vz, r.peak_vz));
  sp.add("flow_rate", spectrum_json(r.psd_flow, r.peak_flow));
  j.add("spectra", sp);
  Json lags, pp, wl;
  pp.add("count", double(r.lags.size())).add("mean_s", r.lag_mean.mean);
  pp.add("stderr", r.lag_mean.stderr_).add("block_length", double(r.lag_mean.block));
  pp.add("slope", r.lag_slope.p[1]).add("slope_stderr", r.lag_slope.err[1]);
  pp.add("slope_warning", r.lag_slope.warning).add("slope_from_s", r.lag_fit_from);
  pp.add("tl_star_s_d2", r.tl_star).add("tl_star_s_d2_stderr", r.tl_star_err);
  pp.add("tl_star_s_mm2", r.tl_star_mm).add("tl_star_s_mm2_stderr", r.tl_star_mm_err);
  wl.add("count", double(r.window_lags.size())).add("mean_s", r.window_lag_mean.mean);
  wl.add("stderr", r.window_lag_mean.stderr_);
  wl.add("slope", r.window_lag_slope.p[1]).add("slope_stderr", r.window_lag_slope.err[1]);
  wl.add("slope_warning", r.window_lag_slope.warning).add("slope_from_s", r.window_lag_fit_from);
  lags.add("per_particle", pp).add("window", wl);
  j.add("time_lags", lags);
  Json fl;
  fl.add("particles_per_second", r.flow_rate.mean).add("stderr", r.flow_rate.stderr_);
  fl.add("kg_per_second", r.flow_kg).add("kg_per_second_stderr", r.flow_kg_err);
  fl.add("exits", double(r.exits)).add("bin_s", r.flow_bin);
  fl.add("block_bins", double(r.flow_rate.block));
  j.add("flow_rate", fl);
  Json cl;
  cl.add("count", double(r.clogs)).add("mean_avalanche", r.avalanche_mean.mean);
  cl.add("mean_avalanche_stderr", r.avalanche_mean.stderr_);
  cl.raw("avalanches", array(r.avalanches));
  j.add("clogs", cl);
  j.raw("warnings", array(r.warnings));
  {
    std::ofstream o(dir / "replay.json");
    o << j.str() << "\n";
    if (!o) throw ReplayError((dir / "replay.json").string() + ": cannot write");
  }

  // Tables and curves.
  write_csv(dir / "series.csv", r.series);
  write_csv(dir / "pdf_vx.csv", pdf_curve(r.pdf_vx));
  write_csv(dir / "pdf_vz.csv", pdf_curve(r.pdf_vz));
  write_csv(dir / "pdf_window_vz.csv", pdf_curve(r.pdf_vmean));
  if (g.quasi2d()) write_csv(dir / "pdf_vy.csv", pdf_curve(r.pdf_vy));
  write_csv(dir / "psd_vz.csv", psd_curve(r.psd_vz));
  write_csv(dir / "psd_flow.csv", psd_curve(r.psd_flow));
  write_csv(dir / "lags.csv", lag_curve(r.lag_pdf, r.lag_slope, r.lag_fit_from));
  write_csv(dir / "window_lags.csv",
            lag_curve(r.window_lag_pdf, r.window_lag_slope, r.window_lag_fit_from));
  write_csv(dir / "profiles.csv", r.profiles);
  write_csv(dir / "flow_rate.csv", r.flow_series);
  write_csv(dir / "clogs.csv", r.clog_list);
  Curve av;
  av.columns = {"avalanche_size", "fraction_at_least"};
  {
    std::vector<double> s = r.avalanches;
    std::sort(s.begin(), s.end());
    for (std::size_t k = 0; k < s.size(); ++k)
      av.rows.push_back({s[k], double(s.size() - k) / double(s.size())});
  }
  write_csv(dir / "avalanches.csv", av);

  // Plots.
  std::vector<std::string> plots;
  auto plot = [&](const std::string& name, const std::string& body) {
    write_plot(dir, name, body);
    plots.push_back(name);
  };
  plot("pdf_velocities",
       "set logscale y\nset yrange [1e-6:1]\nset key bottom center\nset xlabel '(v - <v>) / "
       "sd'\nset ylabel 'PDF'\n"
       "plot 'pdf_vx.csv' skip 1 using 1:($2>0?$2:1/0) with linespoints title 'v_x', "
       "'pdf_vz.csv' skip 1 using 1:($2>0?$2:1/0) with linespoints title 'v_z - window mean', "
       "'pdf_window_vz.csv' skip 1 using 1:($2>0?$2:1/0) with linespoints title 'window mean "
       "v_z', " +
           std::string(g.quasi2d() ? "'pdf_vy.csv' skip 1 using 1:($2>0?$2:1/0) with linespoints "
                                     "title 'v_y (across the cell)', "
                                   : "") +
           "'pdf_vx.csv' skip 1 using 1:4 with lines lw 2 dt 2 title 'unit Gaussian'");
  if (!r.psd_vz.psd.empty()) {
    plot("psd_vz", "set logscale xy\nset xlabel 'f [Hz]'\nset ylabel 'PSD [(m/s)^2/Hz]'\n"
                   "plot 'psd_vz.csv' skip 1 using 1:($2>0?$2:1/0) with lines title "
                   "'window-averaged v_z'");
    plot("psd_flow", "set logscale xy\nset xlabel 'f [Hz]'\nset ylabel 'PSD [(1/s)^2/Hz]'\n"
                     "plot 'psd_flow.csv' skip 1 using 1:($2>0?$2:1/0) with lines title "
                     "'flow rate'");
  }
  plot("lags",
       "set logscale xy\nset xlabel 'time lag [s]'\nset ylabel 'PDF [1/s]'\n"
       "plot 'lags.csv' skip 1 using 3:($4>0?$4:1/0) with points pt 7 title 'per particle', "
       "'lags.csv' skip 1 using 3:6 with lines title sprintf('fit, slope %.3g', " +
           num(std::isfinite(r.lag_slope.p[1]) ? r.lag_slope.p[1] : 0.0) +
           "), 'window_lags.csv' skip 1 using 3:($4>0?$4:1/0) with points pt 5 title 'window', "
           "'window_lags.csv' skip 1 using 3:6 with lines title 'fit (window)'");
  auto profile = [&](const std::string& name, int col, const std::string& label) {
    std::string b = "set xlabel 'x - W/2 [d]'\nset ylabel '" + label + "'\nset key outside\nplot ";
    const std::size_t layers =
        r.profiles.rows.empty() ? 0 : std::size_t(r.profiles.rows.back()[0]) + 1;
    for (std::size_t l = 0; l < layers; ++l)
      b += std::string(l ? ", " : "") + "'profiles.csv' skip 1 using ($1==" + std::to_string(l) +
           "?$3:1/0):" + std::to_string(col) + " with linespoints title 'z = " + std::to_string(l) +
           " d'";
    plot(name, b);
  };
  profile("profile_vz", 5, "v_z [m/s]");
  profile("profile_phi", 6, "packing fraction");
  profile("profile_temperature", 7, "granular temperature [m^2/s^2]");
  if (!r.flow_series.rows.empty())
    plot("flow_rate", "set xlabel 't [s]'\nset ylabel 'flow rate [1/s]'\nplot 'flow_rate.csv' "
                      "skip 1 using 1:2 with lines title '10 ms bins'");
  if (!r.avalanches.empty())
    plot("avalanches", "set logscale y\nset xlabel 'avalanche size [particles]'\nset ylabel "
                       "'fraction >= size'\nplot 'avalanches.csv' skip 1 using 1:2 with steps "
                       "title 'complementary distribution'");
  if (!r.series.rows.empty())
    plot("series", "set xlabel 't [s]'\nset ylabel 'packing fraction'\nset y2label "
                   "'collisions per frame'\nset y2tics\nplot 'series.csv' skip 1 using 1:2 with "
                   "lines title 'phi', '' skip 1 using 1:3 axes x1y2 with impulses title "
                   "'collisions'");
  return plots;
}

void print_headline(const Results& r, const std::string& trajectory) {
  auto pm = [](double v, double e) {
    char b[80];
    if (!std::isfinite(v))
      std::snprintf(b, sizeof b, "none (no samples)");
    else if (!std::isfinite(e))
      std::snprintf(b, sizeof b, "%.5g (no error estimate: too short)", v);
    else
      std::snprintf(b, sizeof b, "%.5g +- %.2g", v, e);
    return std::string(b);
  };
  char model[80] = "";
  if (r.g.quasi2d()) std::snprintf(model, sizeof model, " (quasi2d, depth %g d)", r.g.depth_d);
  std::printf("%s%s: D = %g d window, mu = %g, %llu frames %llu steps apart (%llu flowing, %.4g "
              "s)\n",
              trajectory.c_str(), model, r.window_d, r.g.mu, (unsigned long long)r.frames,
              (unsigned long long)r.stride_steps, (unsigned long long)r.frames_flowing,
              r.flowing_seconds);
  std::printf("  %-34s %s\n", "flow rate [1/s]", pm(r.flow_rate.mean, r.flow_rate.stderr_).c_str());
  std::printf("  %-34s %llu\n", "collisions in the window", (unsigned long long)r.collisions);
  std::printf("  %-34s %s\n", "Gamma [1/s]", pm(r.gamma.mean, r.gamma.stderr_).c_str());
  std::printf("  %-34s %s\n", "Gamma* [1/(s d^2)]", pm(r.gamma_star, r.gamma_star_err).c_str());
  std::printf("  %-34s %s\n", "packing fraction phi", pm(r.phi.mean, r.phi.stderr_).c_str());
  std::printf("  %-34s %s\n", "V_c [m/s]", pm(r.vc.mean, r.vc.stderr_).c_str());
  std::printf("  %-34s %s\n", "granular temperature [m^2/s^2]",
              pm(r.temperature.mean, r.temperature.stderr_).c_str());
  std::printf("  %-34s %s\n", "mean time lag T_L [s]",
              pm(r.lag_mean.mean, r.lag_mean.stderr_).c_str());
  std::printf("  %-34s %s\n", "T_L* [s d^2]", pm(r.tl_star, r.tl_star_err).c_str());
  std::printf("  %-34s %s\n", "lag PDF slope", pm(r.lag_slope.p[1], r.lag_slope.err[1]).c_str());
  std::printf("  %-34s %.3g / %.3g\n", "kurtosis v_x / window v_z", r.pdf_vx.m.kurtosis,
              r.pdf_vmean.m.kurtosis);
  if (r.psd_vz.psd.empty())
    std::printf("  %-34s %s\n", "characteristic frequency", "no spectrum");
  else if (r.peak_vz.found)
    std::printf("  %-34s %.4g Hz (peak %.3g x background)\n", "characteristic frequency",
                r.peak_vz.frequency, r.peak_vz.ratio);
  else
    std::printf("  %-34s none (largest peak %.3g x background < %.3g)\n",
                "characteristic frequency", r.peak_vz.ratio, r.peak_vz.threshold);
  std::printf(
      "  %-34s %llu%s\n", "clogs", (unsigned long long)r.clogs,
      r.clogs ? (", mean avalanche " + pm(r.avalanche_mean.mean, r.avalanche_mean.stderr_)).c_str()
              : "");
  for (const auto& w : r.warnings) std::fprintf(stderr, "silo_replay: warning: %s\n", w.c_str());
}

void write_sweep(const std::vector<Results>& runs, const std::vector<std::string>& paths,
                 const fs::path& dir, bool plots) {
  fs::create_directories(dir);
  Curve t;
  t.columns = {"outlet_d",
               "window_d",
               "friction",
               "seed",
               "particles",
               "flow_rate",
               "flow_rate_stderr",
               "phi",
               "phi_stderr",
               "gamma",
               "gamma_stderr",
               "gamma_star",
               "gamma_star_stderr",
               "vc_m_s",
               "vc_stderr",
               "temperature",
               "tl",
               "tl_stderr",
               "tl_star",
               "tl_star_stderr",
               "clogs",
               "mean_avalanche"};
  for (const auto& r : runs)
    t.rows.push_back({r.g.outlet / r.g.d,
                      r.window_d,
                      r.g.mu,
                      double(r.g.seed),
                      double(r.g.particles),
                      r.flow_rate.mean,
                      r.flow_rate.stderr_,
                      r.phi.mean,
                      r.phi.stderr_,
                      r.gamma.mean,
                      r.gamma.stderr_,
                      r.gamma_star,
                      r.gamma_star_err,
                      r.vc.mean,
                      r.vc.stderr_,
                      r.temperature.mean,
                      r.lag_mean.mean,
                      r.lag_mean.stderr_,
                      r.tl_star,
                      r.tl_star_err,
                      double(r.clogs),
                      r.avalanche_mean.mean});
  write_csv(dir / "sweep.csv", t);
  // Per friction and outlet: the mean over seeds, with the error from their scatter
  // (sd / sqrt(n), n >= 2) beside the one from the runs' own block errors
  // (sqrt(sum err^2) / n): when the first is clearly larger, runs differ by more than their
  // within-run fluctuations say, and the seed error is the one to quote.
  {
    std::map<std::pair<double, double>, std::vector<const Results*>> groups;
    for (const auto& r : runs) groups[{r.g.mu, r.g.outlet / r.g.d}].push_back(&r);
    Curve g;
    g.columns = {"friction", "outlet_d", "runs"};
    const char* names[] = {"flow_rate", "phi", "gamma_star", "vc_m_s", "tl_star"};
    for (const char* n : names)
      for (const char* suffix : {"", "_seed_stderr", "_block_stderr"})
        g.columns.push_back(std::string(n) + suffix);
    for (const auto& [key, rs] : groups) {
      std::vector<double> row = {key.first, key.second, double(rs.size())};
      auto add = [&](auto value, auto error) {
        double m = 0, v = 0, e2 = 0;
        const double n = double(rs.size());
        for (auto* r : rs) m += value(*r) / n, e2 += error(*r) * error(*r);
        for (auto* r : rs) v += (value(*r) - m) * (value(*r) - m);
        row.push_back(m);
        row.push_back(n >= 2 ? std::sqrt(v / (n - 1) / n) : NAN);
        row.push_back(std::sqrt(e2) / n);
      };
      add([](const Results& r) { return r.flow_rate.mean; },
          [](const Results& r) { return r.flow_rate.stderr_; });
      add([](const Results& r) { return r.phi.mean; },
          [](const Results& r) { return r.phi.stderr_; });
      add([](const Results& r) { return r.gamma_star; },
          [](const Results& r) { return r.gamma_star_err; });
      add([](const Results& r) { return r.vc.mean; },
          [](const Results& r) { return r.vc.stderr_; });
      add([](const Results& r) { return r.tl_star; },
          [](const Results& r) { return r.tl_star_err; });
      g.rows.push_back(row);
    }
    write_csv(dir / "sweep_by_outlet.csv", g);
  }
  {
    std::ofstream o(dir / "sweep_runs.txt");
    for (const auto& p : paths) o << p << "\n";
  }
  // Fits per friction over the runs (each run a point with its own error).
  std::map<double, std::vector<const Results*>> by_mu;
  for (const auto& r : runs) by_mu[r.g.mu].push_back(&r);
  Json all;
  std::vector<std::string> names;
  Curve curves;
  curves.columns = {"friction",         "x", "phi_fit", "gamma_star_fit", "vc_fit", "beverloo_fit",
                    "gamma_star_vc_fit"};
  // A fit over the runs whose point and error are defined: a run too short for an error (its
  // error is NaN, stats.hpp) is left out, and the fit says so. p0 from the points kept.
  auto fit_defined = [](const Model& model, const std::vector<double>& x,
                        const std::vector<double>& y, const std::vector<double>& e, auto p0) {
    std::vector<double> kx, ky, ke;
    for (std::size_t k = 0; k < x.size(); ++k)
      if (std::isfinite(x[k]) && std::isfinite(y[k]) && std::isfinite(e[k]))
        kx.push_back(x[k]), ky.push_back(y[k]), ke.push_back(std::max(e[k], 1e-12));
    FitResult r = fit(model, kx, ky, ke, p0(ky.empty() ? 1.0 : ky.back()));
    if (const std::size_t left = x.size() - kx.size(); left > 0)
      r.warning = std::to_string(left) + " of " + std::to_string(x.size()) +
                  " runs left out (no error estimate)" +
                  (r.warning.empty() ? "" : "; " + r.warning);
    return r;
  };
  for (const auto& [mu, rs] : by_mu) {
    std::vector<double> D, phi, phie, gs, gse, vc, vce, q, qe;
    for (auto* r : rs) {
      D.push_back(r->g.outlet / r->g.d);
      phi.push_back(r->phi.mean), phie.push_back(r->phi.stderr_);
      gs.push_back(r->gamma_star), gse.push_back(r->gamma_star_err);
      vc.push_back(r->vc.mean), vce.push_back(r->vc.stderr_);
      q.push_back(r->flow_rate.mean), qe.push_back(r->flow_rate.stderr_);
    }
    std::vector<double> Dm;
    for (double v : D) Dm.push_back(v * rs.front()->g.d);
    const double dmax = *std::max_element(D.begin(), D.end());
    Json f;
    f.add("runs", double(rs.size()));
    using P = std::vector<double>;
    const auto fphi = fit_defined(saturating, D, phi, phie, [](double y) {
      return P{y, -0.2, 3.0};
    });
    f.add("phi_of_D", fit_json(fphi, {"a", "b", "c"}));
    const auto fgs = fit_defined(saturating, D, gs, gse, [](double y) { return P{y, 1.0, 3.0}; });
    f.add("gamma_star_of_D", fit_json(fgs, {"a", "b", "c"}));
    const auto fgv = fit_defined(saturating, vc, gs, gse, [](double y) { return P{y, 1.0, 0.05}; });
    f.add("gamma_star_of_vc", fit_json(fgv, {"a", "b", "c"}));
    auto fvc = fit_defined(exit_velocity, Dm, vc, vce, [](double) { return P{1.0}; });
    if (fvc.warning.empty() && !(fvc.p[0] > 0))
      fvc.warning = "gamma <= 0: the exit velocities are not positive, so V_c = sqrt(gamma g D) "
                    "does not describe them (its error is undefined)";
    f.add("vc_of_D", fit_json(fvc, {"gamma"}));
    const auto fbev = fit_defined(beverloo, D, q, qe, [&](double y) {
      return P{y / std::pow(dmax, 1.5), 1.0};
    });
    f.add("beverloo_n_3_2", fit_json(fbev, {"C", "k"}));
    const auto fbevn = fit_defined(beverloo, D, q, qe, [&](double) {
      return P{fbev.p[0], fbev.p[1], 1.5};
    });
    f.add("beverloo_free_n", fit_json(fbevn, {"C", "k", "n"}));
    all.add("friction_" + num(mu), f);
    const double dmin = *std::min_element(D.begin(), D.end());
    for (int k = 0; k <= 100; ++k) {
      const double x = dmin + (dmax - dmin) * k / 100.0;
      const double vx = fvc.p.empty() ? NAN : exit_velocity(x * rs.front()->g.d, fvc.p);
      curves.rows.push_back({mu, x, saturating(x, fphi.p), saturating(x, fgs.p), vx,
                             beverloo(x, fbev.p), saturating(vx, fgv.p)});
    }
  }
  write_csv(dir / "sweep_fits.csv", curves);
  {
    std::ofstream o(dir / "sweep.json");
    o << all.str() << "\n";
  }
  if (!plots) return;
  auto plot = [&](const std::string& name, const std::string& xl, const std::string& yl,
                  const std::string& xcol, int ycol, int ecol, int fitcol, const std::string& fx) {
    write_plot(dir, name,
               "set xlabel '" + xl + "'\nset ylabel '" + yl + "'\nplot 'sweep.csv' skip 1 using " +
                   xcol + ":" + std::to_string(ycol) + ":" + std::to_string(ecol) +
                   " with yerrorbars pt 7 title 'runs', 'sweep_fits.csv' skip 1 using " + fx + ":" +
                   std::to_string(fitcol) + " with lines title 'fit'");
    names.push_back(name);
  };
  plot("sweep_phi", "D [d]", "packing fraction", "1", 8, 9, 3, "2");
  plot("sweep_gamma_star", "D [d]", "Gamma* [1/(s d^2)]", "1", 12, 13, 4, "2");
  plot("sweep_vc", "D [d]", "V_c [m/s]", "1", 14, 15, 5, "2");
  plot("sweep_flow", "D [d]", "flow rate [1/s]", "1", 6, 7, 6, "2");
  plot("sweep_gamma_star_vc", "V_c [m/s]", "Gamma* [1/(s d^2)]", "14", 12, 13, 7, "5");
  draw_plots(dir, names);
}

} // namespace silo

namespace silo {

void write_snapshot(TrajectoryReader& in, std::uint64_t step, const fs::path& dir, bool plots) {
  fs::create_directories(dir);
  const auto& h = in.header();
  const SiloGeometry g = SiloGeometry::of(h);
  // The recorded frame nearest the step, per recording (bounded memory: two frames).
  std::vector<Frame> best(h.recordings.size());
  std::vector<bool> have(h.recordings.size(), false);
  Frame f;
  auto dist = [&](std::uint64_t s) { return s > step ? s - step : step - s; };
  while (in.next(f))
    if (!have[f.recording] || dist(f.step) < dist(best[f.recording].step))
      best[f.recording] = f, have[f.recording] = true;
  int whole = -1, outlet = -1;
  for (std::size_t r = 0; r < h.recordings.size(); ++r) {
    if (!have[r]) continue;
    if (h.recordings[r].name == "averages" || h.recordings[r].name == "all") whole = int(r);
    if (h.recordings[r].name == "consecutive") outlet = int(r);
  }
  if (whole < 0) whole = outlet;
  if (outlet < 0) outlet = whole;
  if (whole < 0) throw ReplayError("--snapshot: the trajectory holds no frames");
  std::vector<std::string> names;
  auto picture = [&](const Frame& fr, const std::string& region, double x0, double x1, double z0,
                     double z1) {
    Curve c;
    c.columns = {"x_d", "z_d", "r_d", "force_N", "speed_m_s", "omega_rad_s"};
    const bool forces = !fr.fx.empty();
    // Quasi2d: the 3-D magnitudes of force and velocity; omega stays the y spin (the
    // rotation in the picture's plane).
    const bool spatial = fr.y.size() == fr.size() && fr.size() > 0;
    for (std::size_t k = 0; k < fr.size(); ++k) {
      const double r = h.radius[fr.id[k]];
      if (fr.x[k] + r < x0 || fr.x[k] - r > x1 || fr.z[k] + r < z0 || fr.z[k] - r > z1) continue;
      const double force =
          !forces   ? NAN
          : spatial ? std::sqrt(fr.fx[k] * fr.fx[k] + fr.fy[k] * fr.fy[k] + fr.fz[k] * fr.fz[k])
                    : std::hypot(fr.fx[k], fr.fz[k]);
      const double speed =
          spatial ? std::sqrt(fr.vx[k] * fr.vx[k] + fr.vy[k] * fr.vy[k] + fr.vz[k] * fr.vz[k])
                  : std::hypot(fr.vx[k], fr.vz[k]);
      c.rows.push_back({fr.x[k] / g.d, fr.z[k] / g.d, r / g.d, force, speed, fr.w[k]});
    }
    const std::string base = "snapshot_" + region;
    char tstr[32];
    std::snprintf(tstr, sizeof tstr, "%.6g", fr.time);
    write_csv(dir / (base + ".csv"), c);
    char range[200];
    std::snprintf(range, sizeof range, "set xrange [%g:%g]\nset yrange [%g:%g]\n", x0 / g.d,
                  x1 / g.d, z0 / g.d, z1 / g.d);
    const std::string head = std::string(range) +
                             "set size ratio -1\nunset grid\nset xlabel 'x [d]'\nset ylabel 'z "
                             "[d]'\nset title 'step " +
                             std::to_string(fr.step) + ", t = " + std::string(tstr) +
                             " s'\nset palette rgb 33,13,10\n";
    auto one = [&](const std::string& q, int col, const std::string& label,
                   const std::string& extra) {
      write_plot(dir, base + "_" + q,
                 head + extra + "set cblabel '" + label + "'\nplot '" + base +
                     ".csv' skip 1 using 1:2:3:" + std::to_string(col) +
                     " with circles lc palette fs solid noborder notitle");
      names.push_back(base + "_" + q);
    };
    if (forces)
      one("force", 4, "|net contact force| [N]", "set logscale cb\n");
    else
      std::fprintf(stderr,
                   "silo_replay: note: the %s frame at step %llu stores no forces (silo "
                   "scenes: output.consecutive_forces = true); no force picture\n",
                   region.c_str(), (unsigned long long)fr.step);
    one("speed", 5, "speed [m/s]", "");
    one("omega", 6, "angular velocity [rad/s]", "");
  };
  const double xc = 0.5 * g.width, half = 0.5 * g.outlet + 2 * g.d;
  picture(best[std::size_t(whole)], "silo", 0.0, g.width, -g.d, g.height);
  picture(best[std::size_t(outlet)], "outlet", xc - half, xc + half, -2 * g.d, g.outlet + 2 * g.d);
  std::printf("snapshot: silo at step %llu, outlet region at step %llu (asked: %llu), in %s\n",
              (unsigned long long)best[std::size_t(whole)].step,
              (unsigned long long)best[std::size_t(outlet)].step, (unsigned long long)step,
              dir.string().c_str());
  if (plots) draw_plots(dir, names);
}

} // namespace silo
