#pragma once
// The observables of SPEC section 5 from a silo trajectory, in one streaming pass: feed the
// frames and events in file order to add(), then finish(). Memory holds per-frame scalars,
// the window's velocity samples and the collisions (not the frames).
#include <cstdint>
#include <string>
#include <vector>

#include "contacts.hpp"
#include "disc_union.hpp"
#include "fit.hpp"
#include "spectrum.hpp"
#include "stats.hpp"
#include "trajectory.hpp"

namespace silo {

struct ReplayError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// What the analysis needs from the scene in the header (SI units).
struct SiloGeometry {
  double d = 0, width = 0, height = 0, outlet = 0, density = 0, dt = 0;
  double recorded_window = 0, roi_margin = 0; // d units
  std::uint64_t stride = 1;                   // steps between consecutive frames
  double mu = 0, restitution = 0;
  std::uint64_t seed = 0, particles = 0;
  std::string model = "planar";  // the header's: "planar" or "quasi2d"
  double depth_d = 0, depth = 0; // quasi2d: front to back wall, d units and m; 0 when planar
  bool quasi2d() const { return model == "quasi2d"; }
  // Throws ReplayError when the header's scene is not a silo scene.
  static SiloGeometry of(const TrajectoryHeader& h);
};

struct AnalysisOptions {
  double window_d = 0;         // window side in d (0: the scene's outlet)
  std::uint64_t subsample = 1; // use every k-th consecutive frame
  bool allow_coarse_stride = false;
  bool collisions_only = false; // benchmarks: the collision pass alone (no window averages)
};

struct Curve {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
};

struct VelocityPdf {
  Moments m;
  MomentErrors err;
  Histogram h; // of (v - mean) / sd
};

struct Results {
  SiloGeometry g;
  double window_d = 0, window = 0, x0 = 0, x1 = 0; // side (d, m), x range (m)
  std::uint64_t stride_steps = 0;                  // between the frames compared
  double frame_dt = 0;                             // s
  std::uint64_t frames = 0, frames_flowing = 0, gaps = 0;
  double flowing_seconds = 0;
  // Collisions.
  std::uint64_t collisions = 0;
  Estimate gamma;                                  // 1/s
  double gamma_per_d2 = 0, gamma_per_d2_err = 0;   // 1/(s d^2)
  double gamma_per_mm2 = 0, gamma_per_mm2_err = 0; // 1/(s mm^2)
  double gamma_star = 0, gamma_star_err = 0;       // 1/(s d^2), Gamma / (D^2 phi)
  double gamma_star_mm = 0, gamma_star_mm_err = 0; // 1/(s mm^2)
  double single_frame_fraction = 0;                // of the window's contacts seen in one frame
  std::uint64_t contacts_ended = 0;
  std::vector<std::string> warnings;
  // Window averages.
  Estimate phi, temperature, vz_window; // -, m^2/s^2, m/s
  Estimate vc;                          // m/s, downward positive
  std::uint64_t vc_samples = 0;
  VelocityPdf pdf_vx, pdf_vz, pdf_vmean;
  VelocityPdf pdf_vy; // quasi2d only: v_y (across the cell) of each particle in the window
  Spectrum psd_vz, psd_flow;
  Peak peak_vz, peak_flow;
  std::uint64_t spectrum_frames = 0;
  // Time lags.
  std::vector<double> lags, window_lags; // s
  Estimate lag_mean, window_lag_mean;
  Histogram lag_pdf, window_lag_pdf;
  FitResult lag_slope, window_lag_slope;            // log10 pdf = p0 + p1 log10 lag, over the tail
  double lag_fit_from = 0, window_lag_fit_from = 0; // s: the tail starts at the median lag
  double tl_star = 0, tl_star_err = 0, tl_star_mm = 0, tl_star_mm_err = 0;
  // Profiles: rows of layer, z (d), x (d), samples, v_z, phi, temperature.
  Curve profiles;
  // Flow.
  Estimate flow_rate; // particles/s
  double flow_kg = 0, flow_kg_err = 0, flow_bin = 0;
  std::uint64_t exits = 0;
  Curve flow_series; // time, rate
  std::vector<double> avalanches;
  Estimate avalanche_mean;
  std::uint64_t clogs = 0;
  Curve clog_list; // onset, detection, removal end, avalanche
  Curve series;    // per flowing frame: time, phi, collisions, vz_window, temperature
};

class Analysis {
public:
  Analysis(const TrajectoryHeader& h, const AnalysisOptions& opt);
  void add(const Frame& f);
  void add(const Event& e);
  Results finish();

private:
  struct FrameRow {
    double time;
    double phi, vz, temperature, vc_sum;
    std::uint32_t n_window, vc_n, collisions;
    bool compared; // a valid previous frame existed
    std::uint64_t sample_begin;
  };
  struct Collision {
    double t;
    std::uint32_t a, b;
  };
  void end_frame(std::uint64_t step); // the present frame becomes the previous one
  const TrajectoryHeader& h_;
  AnalysisOptions opt_;
  Results r_;
  ContactFinder finder_;
  std::vector<std::uint64_t> keys_, prev_keys_;
  std::vector<std::uint32_t> prev_start_, start_; // frame index where each contact began
  std::vector<std::uint8_t> prev_inwin_, inwin_;  // its contact point was in the window then
  std::vector<std::uint8_t> teleported_;          // by id, since the previous frame
  std::vector<std::uint32_t> teleported_list_;
  std::uint64_t prev_step_ = UINT64_MAX, seen_ = 0, index_ = 0;
  std::vector<FrameRow> rows_;
  std::vector<double> vx_, vz_; // window samples, per frame from sample_begin
  std::vector<double> vy_;      // quasi2d: the same samples' v_y
  bool spatial_ = false;        // a quasi2d trajectory
  DiscUnion union_;             // quasi2d: the frame's projected discs
  std::vector<Collision> coll_;
  std::vector<std::uint64_t> duration_counts_; // contacts ended, by frames in contact
  std::vector<double> exit_times_, onsets_, detections_, removals_;
  std::vector<double> avalanche_at_detection_;
  double t_first_ = -1, t_end_ = 0;
  std::uint32_t consecutive_ = 0; // the recording analysed
  // Profiles: per layer and x bin, sums.
  std::size_t nbin_ = 0, nlayer_ = 0;
  std::vector<double> p_n_, p_vz_, p_vx_, p_vx2_, p_vz2_, p_area_;
};

// The model of a trajectory in words, for `silo_replay info`: "planar", or "quasi2d, depth
// 1.1 d = 0.0011 m" (depth_d of the scene in silo.diameter for a silo scene, in the largest
// particle diameter for an explicit one).
std::string describe_model(const TrajectoryHeader& h);

// A short trajectory check before the analysis: every reason it cannot be analysed, as one
// message naming what is missing and how to get it (empty when it can).
std::string analysis_precheck(const TrajectoryReader& in, const AnalysisOptions& opt);

} // namespace silo
