#include "analysis.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <toml++/toml.h>

#include "geometry.hpp"

namespace silo {

SiloGeometry SiloGeometry::of(const TrajectoryHeader& h) {
  toml::table t;
  try {
    t = toml::parse(h.scene_toml);
  } catch (const toml::parse_error& e) {
    throw ReplayError(std::string("the scene stored in the trajectory does not parse: ") +
                      std::string(e.description()));
  }
  if (!t.contains("silo"))
    throw ReplayError("not a silo trajectory: its scene has no [silo] table, so there is no "
                      "outlet and no window above it (analyse a trajectory written by a silo "
                      "scene; explicit scenes can be exported with --export)");
  auto num = [&](const char* table, const char* key) {
    auto v = t[table][key].value<double>();
    if (!v)
      throw ReplayError(std::string("the trajectory's scene lacks ") + table + "." + key +
                        " (written by an older silo_run?)");
    return *v;
  };
  SiloGeometry g;
  g.d = num("silo", "diameter");
  g.width = num("silo", "width_d") * g.d;
  g.height = num("silo", "height_d") * g.d;
  g.outlet = num("silo", "outlet_d") * g.d;
  g.particles = std::uint64_t(num("silo", "particles"));
  g.density = num("material", "density");
  g.mu = num("material", "friction");
  g.restitution = num("material", "restitution");
  g.recorded_window = num("record", "window_d");
  g.roi_margin = num("record", "roi_margin_d");
  g.stride = std::uint64_t(num("record", "stride_steps"));
  g.seed = std::uint64_t(num("protocol", "seed"));
  g.dt = h.dt;
  g.model = h.model;
  if (g.quasi2d()) {
    auto depth = t["depth_d"].value<double>();
    if (!depth)
      throw ReplayError("the trajectory's scene lacks depth_d (a quasi2d scene states the "
                        "distance between its front and back walls)");
    g.depth_d = *depth, g.depth = *depth * g.d;
  } else if (h.model != "planar") {
    throw ReplayError("the trajectory's model is \"" + h.model +
                      "\": silo_replay knows \"planar\" and \"quasi2d\"");
  }
  return g;
}

std::string describe_model(const TrajectoryHeader& h) {
  if (h.model != "quasi2d") return h.model;
  std::string out = h.model;
  toml::table t;
  try {
    t = toml::parse(h.scene_toml);
  } catch (const toml::parse_error&) {
    return out + ", depth unknown (the stored scene does not parse)";
  }
  const auto depth_d = t["depth_d"].value<double>();
  if (!depth_d) return out + ", depth unknown (the stored scene has no depth_d)";
  // The unit of depth_d: silo.diameter in a silo scene, the largest particle otherwise.
  double unit = 0;
  if (auto d = t["silo"]["diameter"].value<double>())
    unit = *d;
  else
    for (double r : h.radius) unit = std::max(unit, 2 * r);
  char buf[160];
  std::snprintf(buf, sizeof buf, ", depth %g d = %g m", *depth_d, *depth_d * unit);
  return out + buf;
}

namespace {
std::uint32_t recording_index(const TrajectoryHeader& h, const char* name) {
  for (std::size_t k = 0; k < h.recordings.size(); ++k)
    if (h.recordings[k].name == name) return std::uint32_t(k);
  return UINT32_MAX;
}
} // namespace

std::string analysis_precheck(const TrajectoryReader& in, const AnalysisOptions& opt) {
  const auto& h = in.header();
  SiloGeometry g;
  try {
    g = SiloGeometry::of(h);
  } catch (const ReplayError& e) {
    return e.what();
  }
  const double wd = opt.window_d > 0 ? opt.window_d : g.outlet / g.d;
  char buf[600];
  if (wd * g.d > g.width || wd * g.d > g.height) {
    std::snprintf(buf, sizeof buf,
                  "--window %g: the window must fit in the silo (0 < D <= %g d, its width, and "
                  "<= %g d, its height)",
                  wd, g.width / g.d, g.height / g.d);
    return buf;
  }
  if (wd > g.recorded_window + 1e-12) {
    std::snprintf(buf, sizeof buf,
                  "--window %g: the consecutive frames cover only the %g d window the run "
                  "recorded (record.window_d, plus record.roi_margin_d = %g d around it); use "
                  "--window <= %g, or run silo_run again with record.window_d = %g",
                  wd, g.recorded_window, g.roi_margin, g.recorded_window, wd);
    return buf;
  }
  const auto rc = recording_index(h, "consecutive");
  const std::uint64_t n = rc == UINT32_MAX ? 0 : in.frame_count(rc);
  const std::uint64_t k = std::max<std::uint64_t>(1, opt.subsample);
  if ((n + k - 1) / k < 2) { // the frames kept: 0, K, 2K, ... below n
    std::snprintf(buf, sizeof buf,
                  "the trajectory has %llu consecutive frames%s: collision statistics need at "
                  "least 2 (thousands for useful errors); run silo_run with "
                  "record.consecutive_frames = 20000 (scenes/reference.toml does)",
                  (unsigned long long)n, opt.subsample > 1 ? " before --subsample" : "");
    return buf;
  }
  return "";
}

Analysis::Analysis(const TrajectoryHeader& h, const AnalysisOptions& opt) : h_(h), opt_(opt) {
  r_.g = SiloGeometry::of(h);
  const auto& g = r_.g;
  r_.window_d = opt.window_d > 0 ? opt.window_d : g.outlet / g.d;
  r_.window = r_.window_d * g.d;
  r_.x0 = 0.5 * (g.width - r_.window);
  r_.x1 = 0.5 * (g.width + r_.window);
  r_.stride_steps = g.stride * std::max<std::uint64_t>(1, opt.subsample);
  r_.frame_dt = double(r_.stride_steps) * g.dt;
  consecutive_ = recording_index(h, "consecutive");
  if (consecutive_ == UINT32_MAX)
    throw ReplayError("the trajectory has no `consecutive` recording");
  teleported_.assign(h.radius.size(), 0);
  spatial_ = g.quasi2d();
  nlayer_ = std::max<std::size_t>(1, std::size_t(std::floor(r_.window_d)));
  nbin_ = std::max<std::size_t>(1, std::size_t(std::ceil(2 * r_.window_d - 1e-9)));
  for (auto* v : {&p_n_, &p_vz_, &p_vx_, &p_vx2_, &p_vz2_, &p_area_})
    v->assign(nlayer_ * nbin_, 0.0);
  duration_counts_.assign(65, 0);
}

void Analysis::add(const Event& e) {
  t_end_ = std::max(t_end_, e.time);
  switch (e.kind) {
  case Event::Kind::outlet_opened:
    break;
  case Event::Kind::exited:
    exit_times_.insert(exit_times_.end(), e.ids.size(), e.time);
    break;
  case Event::Kind::clog_onset:
    onsets_.push_back(e.value);
    detections_.push_back(e.time);
    break;
  case Event::Kind::arch_removed:
    removals_.push_back(e.time);
    if (!detections_.empty() && detections_.back() == e.time &&
        avalanche_at_detection_.size() < detections_.size())
      avalanche_at_detection_.push_back(e.value);
    [[fallthrough]];
  case Event::Kind::reinserted:
    for (auto id : e.ids)
      if (id < teleported_.size() && !teleported_[id]) {
        teleported_[id] = 1;
        teleported_list_.push_back(id);
      }
    break;
  }
}

void Analysis::add(const Frame& f) {
  t_end_ = std::max(t_end_, f.time);
  if (f.recording != consecutive_) return;
  if (seen_++ % std::max<std::uint64_t>(1, opt_.subsample) != 0) return;
  const auto& g = r_.g;
  const double D = r_.window, x0 = r_.x0, x1 = r_.x1;
  const std::size_t n = f.size();
  if (t_first_ < 0) t_first_ = f.time;
  const bool compared = prev_step_ != UINT64_MAX && f.step - prev_step_ == r_.stride_steps;
  if (prev_step_ != UINT64_MAX && !compared) ++r_.gaps;
  if (!compared) prev_keys_.clear(), prev_start_.clear(), prev_inwin_.clear();

  if (spatial_ && (f.y.size() != n || f.vy.size() != n))
    throw ReplayError("a frame of this quasi2d trajectory lacks y or vy (step " +
                      std::to_string(f.step) + ")");
  // Quasi-2D: the 3-D contact test, and the pairs whose projections overlap for phi.
  finder_.find(f, h_.radius, keys_, spatial_ && !opt_.collisions_only);
  const auto& rad = finder_.radius();

  FrameRow row{};
  row.time = f.time;
  row.compared = compared;
  row.sample_begin = vx_.size();
  const std::uint32_t unknown = UINT32_MAX, idx = std::uint32_t(index_);
  start_.clear(), inwin_.clear();
  double lens = 0.0;
  std::size_t j = 0;
  auto ended = [&](std::size_t jj) {
    if (prev_start_[jj] != unknown && prev_inwin_[jj]) {
      const std::size_t dur = idx - prev_start_[jj];
      ++duration_counts_[std::min(dur, duration_counts_.size() - 1)];
    }
  };
  for (std::size_t i = 0; i < keys_.size(); ++i) {
    const std::uint64_t key = keys_[i];
    while (j < prev_keys_.size() && prev_keys_[j] < key) ended(j++);
    const std::uint32_t a = finder_.first()[i], b = finder_.second()[i];
    const bool continuing = j < prev_keys_.size() && prev_keys_[j] == key;
    // The contact point only where it is needed: a new contact, or the lens for phi (planar;
    // quasi2d: the 3-D point, whose x and z are tested against the window).
    bool in = false;
    if (spatial_) {
      if (!continuing) {
        const Point3 p =
            contact_point(f.x[a], f.y[a], f.z[a], rad[a], f.x[b], f.y[b], f.z[b], rad[b]);
        in = p.x >= x0 && p.x <= x1 && p.z >= 0.0 && p.z <= D;
      }
    } else if (!continuing || !opt_.collisions_only) {
      const Point p = contact_point(f.x[a], f.z[a], rad[a], f.x[b], f.z[b], rad[b]);
      in = p.x >= x0 && p.x <= x1 && p.z >= 0.0 && p.z <= D;
      if (in && !opt_.collisions_only) {
        const double dx = f.x[b] - f.x[a], dz = f.z[b] - f.z[a];
        lens += lens_area(rad[a], rad[b], std::sqrt(dx * dx + dz * dz));
      }
    }
    if (continuing) {
      start_.push_back(prev_start_[j]);
      inwin_.push_back(prev_inwin_[j]);
      ++j;
      continue;
    }
    // A new contact: a collision when the previous frame was compared and neither particle
    // was teleported in between (a re-inserted particle did not move there).
    const bool teleport = teleported_[key_lo(key)] || teleported_[key_hi(key)];
    start_.push_back(compared && !teleport ? idx : unknown);
    inwin_.push_back(in);
    if (compared && in && !teleport) {
      coll_.push_back({f.time, key_lo(key), key_hi(key)});
      ++row.collisions;
    }
  }
  while (j < prev_keys_.size()) ended(j++);
  if (opt_.collisions_only) {
    rows_.push_back(row);
    end_frame(f.step);
    return;
  }

  // Window: area, velocities, temperature; the outlet cell; profiles. The area: planar, each
  // disc clipped exactly minus the lenses above; quasi2d, the union of the projected discs
  // clipped exactly (their overlaps are not small there: spheres pass in front of each other).
  double area = 0.0, svx = 0, svz = 0;
  std::uint32_t nw = 0;
  const double half_d = 0.5 * g.d, xc = 0.5 * g.width;
  if (spatial_) {
    // Arcs only for the discs that reach the window or the profile bins (x0..x1, z from -d/2).
    const auto& pa = finder_.projected_first();
    const double top = std::max(D, (double(nlayer_) - 0.5) * g.d);
    union_.build(f.x.data(), f.z.data(), rad.data(), n, pa.data(),
                 finder_.projected_second().data(), pa.size(),
                 {x0, std::max(x1, x0 + double(nbin_) * half_d), -half_d, top});
    area = union_.area_in_rect(x0, x1, 0.0, D);
  }
  for (std::size_t k = 0; k < n; ++k) {
    const double x = f.x[k], z = f.z[k], r = rad[k];
    if (!spatial_) area += disc_in_rect(x, z, r, x0, x1, 0.0, D);
    if (x >= x0 && x < x1 && z >= 0.0 && z < D) {
      ++nw, svx += f.vx[k], svz += f.vz[k];
      vx_.push_back(f.vx[k]);
      vz_.push_back(f.vz[k]);
      if (spatial_) vy_.push_back(f.vy[k]);
    }
    if (std::fabs(x - xc) < half_d && std::fabs(z) < half_d) row.vc_sum += f.vz[k], ++row.vc_n;
    const double lz = std::floor(z / g.d + 0.5), bx = std::floor((x - x0) / half_d);
    if (lz >= 0 && lz < double(nlayer_) && bx >= 0 && bx < double(nbin_)) {
      const std::size_t c = std::size_t(lz) * nbin_ + std::size_t(bx);
      p_n_[c] += 1, p_vz_[c] += f.vz[k], p_vx_[c] += f.vx[k];
      p_vx2_[c] += f.vx[k] * f.vx[k], p_vz2_[c] += f.vz[k] * f.vz[k];
    }
  }
  // Areas per profile bin on every 10th frame (exact clipping costs; neighbouring frames are
  // strongly correlated anyway).
  if (index_ % 10 == 0 && spatial_) {
    for (std::size_t l = 0; l < nlayer_; ++l)
      for (std::size_t b = 0; b < nbin_; ++b) {
        const double bx0 = x0 + double(b) * half_d, lz0 = (double(l) - 0.5) * g.d;
        p_area_[l * nbin_ + b] += union_.area_in_rect(bx0, bx0 + half_d, lz0, lz0 + g.d);
      }
  } else if (index_ % 10 == 0) {
    for (std::size_t k = 0; k < n; ++k) {
      const double x = f.x[k], z = f.z[k], r = rad[k];
      const long l0 = std::max(0L, long(std::floor((z - r) / g.d + 0.5)));
      const long l1 = std::min(long(nlayer_) - 1, long(std::floor((z + r) / g.d + 0.5)));
      const long b0 = std::max(0L, long(std::floor((x - r - x0) / half_d)));
      const long b1 = std::min(long(nbin_) - 1, long(std::floor((x + r - x0) / half_d)));
      for (long l = l0; l <= l1; ++l)
        for (long b = b0; b <= b1; ++b) {
          const double bx0 = x0 + double(b) * half_d, lz0 = (double(l) - 0.5) * g.d;
          p_area_[std::size_t(l) * nbin_ + std::size_t(b)] +=
              disc_in_rect(x, z, r, bx0, bx0 + half_d, lz0, lz0 + g.d);
        }
    }
  }
  row.n_window = nw;
  row.phi = spatial_ ? area / (D * D) : (area - lens) / (D * D);
  row.vz = nw ? svz / nw : 0.0;
  if (nw >= 2) {
    const double mx = svx / nw, mz = svz / nw;
    double vxx = 0, vzz = 0;
    for (std::size_t s = row.sample_begin; s < vx_.size(); ++s)
      vxx += (vx_[s] - mx) * (vx_[s] - mx), vzz += (vz_[s] - mz) * (vz_[s] - mz);
    row.temperature = 0.5 * (vxx + vzz) / nw;
  }
  for (std::size_t s = row.sample_begin; s < vz_.size(); ++s) vz_[s] -= row.vz;
  rows_.push_back(row);
  end_frame(f.step);
}

void Analysis::end_frame(std::uint64_t step) {
  for (auto id : teleported_list_) teleported_[id] = 0;
  teleported_list_.clear();
  prev_keys_.swap(keys_), prev_start_.swap(start_), prev_inwin_.swap(inwin_);
  prev_step_ = step;
  ++index_;
}

namespace {

VelocityPdf pdf_of(std::vector<double> v) {
  VelocityPdf p;
  p.m = moments(v);
  p.err = moment_errors(v);
  if (p.m.sd > 0)
    for (double& x : v) x = (x - p.m.mean) / p.m.sd;
  p.h = histogram(v, -6.0, 6.0, 48);
  return p;
}

// The slope of the PDF's tail in log-log: bins whose lower edge is at or above the median lag
// (below it, rattling contacts that break and re-form within a few steps dominate), with at
// least min_count lags each.
FitResult loglog_slope(const Histogram& h, std::size_t min_count, double from) {
  std::vector<double> x, y, s;
  for (std::size_t b = 0; b < h.counts.size(); ++b) {
    if (h.counts[b] < double(min_count) || h.edges[b] < from) continue;
    x.push_back(std::log10(std::sqrt(h.edges[b] * h.edges[b + 1])));
    y.push_back(std::log10(h.density[b]));
    s.push_back(1.0 / (std::log(10.0) * std::sqrt(h.counts[b])));
  }
  if (x.size() < 3) {
    FitResult r;
    r.p = {NAN, NAN}, r.err = {NAN, NAN};
    r.warning = "fewer than 3 bins with " + std::to_string(min_count) + " or more lags";
    return r;
  }
  return fit([](double xx, const std::vector<double>& p) { return p[0] + p[1] * xx; }, x, y, s,
             {y[0], -2.0});
}

} // namespace

Results Analysis::finish() {
  Results r = std::move(r_);
  const auto& g = r.g;
  const double Dd = r.window_d, Dmm = r.window * 1e3, fdt = r.frame_dt;
  // Clogged intervals: from each onset to the last arch removal before the next exit.
  struct Interval {
    double a, b;
  };
  std::vector<Interval> clogged;
  for (std::size_t c = 0; c < onsets_.size(); ++c) {
    const double det = detections_[c];
    const auto ex = std::upper_bound(exit_times_.begin(), exit_times_.end(), det);
    const double next_exit = ex == exit_times_.end() ? INFINITY : *ex;
    double end = det;
    for (double t : removals_)
      if (t >= det && t < next_exit) end = std::max(end, t);
    if (next_exit == INFINITY) end = INFINITY;
    clogged.push_back({onsets_[c], end});
    r.clog_list.rows.push_back(
        {onsets_[c], det, end,
         c < avalanche_at_detection_.size() ? avalanche_at_detection_[c] : NAN});
  }
  r.clog_list.columns = {"onset_s", "detection_s", "flowing_again_s", "avalanche_size"};
  r.clogs = onsets_.size();
  r.avalanches = avalanche_at_detection_;
  auto interval_of = [&](double t) -> long { // -1 when clogged, else the flowing stretch index
    long k = 0;
    for (const auto& c : clogged) {
      if (t >= c.a && t < c.b) return -1;
      if (t >= c.b) ++k;
    }
    return k;
  };
  auto flowing = [&](double t) { return interval_of(t) >= 0; };

  // Per-frame series over the flowing frames.
  std::vector<double> gam, phi, temp, vzw, vx, vz, vy, flow_times, lag_end, wlag_end;
  // V_c as the mean over particle samples, sum(v) / sum(n), blocked by frames.
  std::vector<double> vc_num, vc_den;
  r.series.columns = {"time_s", "phi", "collisions", "vz_window_m_s", "temperature_m2_s2"};
  std::size_t best_begin = 0, best_len = 0, run_begin = 0, run_len = 0;
  for (std::size_t k = 0; k < rows_.size(); ++k) {
    const auto& row = rows_[k];
    const bool fl = flowing(row.time);
    const bool continues = fl && row.compared && run_len > 0 &&
                           interval_of(row.time) == interval_of(rows_[k - 1].time);
    if (continues)
      ++run_len;
    else if (fl)
      run_begin = k, run_len = 1;
    else
      run_len = 0;
    if (run_len > best_len) best_len = run_len, best_begin = run_begin;
    if (!fl) continue;
    ++r.frames_flowing;
    flow_times.push_back(row.time);
    phi.push_back(row.phi);
    vzw.push_back(row.vz);
    if (row.n_window >= 2) temp.push_back(row.temperature);
    vc_num.push_back(-row.vc_sum), vc_den.push_back(double(row.vc_n));
    r.vc_samples += row.vc_n;
    const std::uint64_t end = k + 1 < rows_.size() ? rows_[k + 1].sample_begin : vx_.size();
    vx.insert(vx.end(), vx_.begin() + long(row.sample_begin), vx_.begin() + long(end));
    vz.insert(vz.end(), vz_.begin() + long(row.sample_begin), vz_.begin() + long(end));
    if (spatial_)
      vy.insert(vy.end(), vy_.begin() + long(row.sample_begin), vy_.begin() + long(end));
    if (row.compared) gam.push_back(double(row.collisions) / fdt);
    r.series.rows.push_back({row.time, row.phi, double(row.collisions), row.vz, row.temperature});
  }
  r.frames = rows_.size();
  r.flowing_seconds = double(gam.size()) * fdt;

  // Collisions in flowing time.
  std::vector<Collision> coll;
  for (const auto& c : coll_)
    if (flowing(c.t)) coll.push_back(c);
  r.collisions = coll.size();
  r.gamma = block_average(gam);
  r.phi = block_average(phi);
  r.temperature = block_average(temp);
  r.vz_window = block_average(vzw);
  r.vc = block_ratio(vc_num, vc_den);
  const double ph = r.phi.mean, phe = r.phi.stderr_;
  const double G = r.gamma.mean, Ge = r.gamma.stderr_;
  r.gamma_per_d2 = G / (Dd * Dd), r.gamma_per_d2_err = Ge / (Dd * Dd);
  r.gamma_per_mm2 = G / (Dmm * Dmm), r.gamma_per_mm2_err = Ge / (Dmm * Dmm);
  if (ph > 0 && G > 0) {
    const double rel = std::hypot(Ge / G, phe / ph);
    r.gamma_star = G / (Dd * Dd * ph), r.gamma_star_err = r.gamma_star * rel;
    r.gamma_star_mm = G / (Dmm * Dmm * ph), r.gamma_star_mm_err = r.gamma_star_mm * rel;
  }

  // Contact durations: a stride too coarse sees most contacts in a single frame.
  std::uint64_t ended = 0;
  for (auto c : duration_counts_) ended += c;
  r.contacts_ended = ended;
  r.single_frame_fraction = ended ? double(duration_counts_[1]) / double(ended) : 0.0;

  // Velocity PDFs.
  r.pdf_vx = pdf_of(std::move(vx));
  r.pdf_vz = pdf_of(std::move(vz));
  r.pdf_vmean = pdf_of(vzw);
  if (spatial_) r.pdf_vy = pdf_of(std::move(vy));

  // Spectra over the longest stretch of consecutive flowing frames.
  r.spectrum_frames = best_len;
  if (best_len >= 64) {
    std::vector<double> s, q;
    for (std::size_t k = best_begin; k < best_begin + best_len; ++k) {
      s.push_back(rows_[k].vz);
      const double t1 = rows_[k].time, t0 = t1 - fdt;
      const auto a = std::upper_bound(exit_times_.begin(), exit_times_.end(), t0);
      const auto b = std::upper_bound(exit_times_.begin(), exit_times_.end(), t1);
      q.push_back(double(b - a) / fdt);
    }
    r.psd_vz = welch_psd(s, fdt);
    r.psd_flow = welch_psd(q, fdt);
    r.peak_vz = characteristic_frequency(r.psd_vz);
    r.peak_flow = characteristic_frequency(r.psd_flow);
  } else {
    r.warnings.push_back("fewer than 64 consecutive flowing frames (" + std::to_string(best_len) +
                         "): no spectra");
  }

  // Time lags: per particle between its successive collisions in the window, within one
  // flowing stretch; and between consecutive collisions in the window.
  {
    std::vector<double> last(h_.radius.size(), -1.0);
    std::vector<long> last_iv(h_.radius.size(), -2);
    double prev_t = -1;
    long prev_iv = -2;
    for (const auto& c : coll) {
      const long iv = interval_of(c.t);
      for (auto id : {c.a, c.b}) {
        if (last[id] >= 0 && last_iv[id] == iv) {
          r.lags.push_back(c.t - last[id]);
          lag_end.push_back(c.t);
        }
        last[id] = c.t, last_iv[id] = iv;
      }
      if (prev_t >= 0 && prev_iv == iv) {
        r.window_lags.push_back(c.t - prev_t);
        wlag_end.push_back(c.t);
      }
      prev_t = c.t, prev_iv = iv;
    }
  }
  // Mean lags with errors from blocks of frames (lags ending in the same stretch of time share
  // its flow): the ratio of the lags' sum to their count, per frame, blocked.
  auto per_frame_mean = [&](const std::vector<double>& v, const std::vector<double>& end) {
    std::vector<double> sum(flow_times.size(), 0.0), count(flow_times.size(), 0.0);
    for (std::size_t k = 0; k < v.size(); ++k) {
      auto it = std::lower_bound(flow_times.begin(), flow_times.end(), end[k]);
      if (it == flow_times.end()) --it;
      sum[std::size_t(it - flow_times.begin())] += v[k];
      count[std::size_t(it - flow_times.begin())] += 1;
    }
    return block_ratio(sum, count);
  };
  r.lag_mean = per_frame_mean(r.lags, lag_end);
  r.window_lag_mean = per_frame_mean(r.window_lags, wlag_end);
  auto lag_hist = [&](const std::vector<double>& v) {
    double hi = fdt * 10;
    for (double x : v) hi = std::max(hi, x * 1.0001);
    return log_histogram(v, fdt * 0.9999, hi, 5);
  };
  r.lag_pdf = lag_hist(r.lags);
  r.window_lag_pdf = lag_hist(r.window_lags);
  auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  r.lag_fit_from = median(r.lags);
  r.window_lag_fit_from = median(r.window_lags);
  r.lag_slope = loglog_slope(r.lag_pdf, 10, r.lag_fit_from);
  r.window_lag_slope = loglog_slope(r.window_lag_pdf, 10, r.window_lag_fit_from);
  if (ph > 0) {
    const double T = r.lag_mean.mean, Te = r.lag_mean.stderr_;
    const double rel = T > 0 ? std::hypot(Te / T, phe / ph) : 0.0;
    r.tl_star = T * Dd * Dd * ph, r.tl_star_err = r.tl_star * rel;
    r.tl_star_mm = T * Dmm * Dmm * ph, r.tl_star_mm_err = r.tl_star_mm * rel;
  }

  // Profiles.
  r.profiles.columns = {"layer", "z_d", "x_d", "samples", "vz_m_s", "phi", "temperature_m2_s2"};
  const double area_frames = double((rows_.size() + 9) / 10);
  for (std::size_t l = 0; l < nlayer_; ++l)
    for (std::size_t b = 0; b < nbin_; ++b) {
      const std::size_t c = l * nbin_ + b;
      const double nn = p_n_[c];
      const double mx = nn ? p_vx_[c] / nn : 0, mz = nn ? p_vz_[c] / nn : 0;
      const double tt = nn > 1 ? 0.5 * (p_vx2_[c] / nn - mx * mx + p_vz2_[c] / nn - mz * mz) : 0;
      const double xb = (r.x0 + (double(b) + 0.5) * 0.5 * g.d - 0.5 * g.width) / g.d;
      r.profiles.rows.push_back(
          {double(l), double(l), xb, nn, mz, p_area_[c] / (area_frames * 0.5 * g.d * g.d), tt});
    }

  // Flow rate over the recordings, clogged time excluded, in bins of 10 ms.
  {
    const double t0 = t_first_, t1 = t_end_;
    r.flow_bin = 0.01;
    const std::size_t nb = t1 > t0 ? std::size_t(std::floor((t1 - t0) / r.flow_bin)) : 0;
    std::vector<double> counts(nb, 0.0), flow_time(nb, r.flow_bin);
    std::uint64_t exits = 0;
    for (double t : exit_times_) {
      if (t <= t0 || t > t1 || !flowing(t)) continue;
      ++exits;
      const std::size_t b = std::size_t((t - t0) / r.flow_bin);
      if (b < nb) counts[b] += 1;
    }
    double clogged_time = 0.0;
    for (const auto& c : clogged) {
      const double a = std::max(c.a, t0), b = std::min(c.b, t1);
      if (b <= a) continue;
      clogged_time += b - a;
      for (std::size_t k = 0; k < nb; ++k) {
        const double ba = t0 + double(k) * r.flow_bin, bb = ba + r.flow_bin;
        flow_time[k] -= std::max(0.0, std::min(b, bb) - std::max(a, ba));
      }
    }
    std::vector<double> rates;
    r.flow_series.columns = {"time_s", "particles_per_second"};
    for (std::size_t k = 0; k < nb; ++k) {
      if (flow_time[k] < r.flow_bin * (1 - 1e-9)) continue; // partly clogged: left out
      rates.push_back(counts[k] / r.flow_bin);
      r.flow_series.rows.push_back({t0 + (double(k) + 0.5) * r.flow_bin, rates.back()});
    }
    r.exits = exits;
    r.flow_rate = block_average(rates);
    const double span = (t1 - t0) - clogged_time;
    if (span > 0) r.flow_rate.mean = double(exits) / span; // every exit, not only whole bins
    const double m = std::numbers::pi / 6 * g.d * g.d * g.d * g.density;
    r.flow_kg = r.flow_rate.mean * m, r.flow_kg_err = r.flow_rate.stderr_ * m;
  }
  r.avalanche_mean = block_average(r.avalanches, 1);

  // The stride against the contact durations present: on the reference silo more than 10 %
  // of contacts seen in a single frame goes with more than 5 % of the collisions missed
  // (docs/replay.md, perf/replay_stride.sh).
  if (r.single_frame_fraction > 0.1 && !opt_.allow_coarse_stride) {
    char buf[500];
    std::snprintf(
        buf, sizeof buf,
        "frames %llu steps apart are too coarse for these contacts: %.0f %% of the "
        "window's contacts were seen in a single frame (at most 10 %% keeps the "
        "collisions missed below about 5 %%); record with a smaller record.stride_steps (or use a "
        "smaller --subsample), or pass --allow-coarse-stride to analyse anyway",
        (unsigned long long)r.stride_steps, 100 * r.single_frame_fraction);
    throw ReplayError(buf);
  }
  if (r.stride_steps > 1) {
    char buf[300];
    std::snprintf(buf, sizeof buf,
                  "frames %llu steps apart: contacts shorter than that are missed (%.1f %% of "
                  "the window's contacts were seen in a single frame; docs/replay.md gives the "
                  "measured loss)",
                  (unsigned long long)r.stride_steps, 100 * r.single_frame_fraction);
    r.warnings.push_back(buf);
  }
  if (r.collisions == 0) r.warnings.push_back("no collisions in the window");
  if (r.gaps) r.warnings.push_back(std::to_string(r.gaps) + " gaps in the consecutive frames");
  return r;
}

} // namespace silo
