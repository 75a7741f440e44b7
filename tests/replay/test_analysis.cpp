// silo_replay's observables on synthetic trajectories whose answers are known exactly: exact
// disc clipping and the hexagonal packing fraction, two particles colliding periodically
// (collision frequency and time lags), a sinusoid in the mean velocity (spectral peak,
// Parseval), Gaussian velocities (PDF and moments), fits on data from known parameters, block
// averaging of a correlated series, and the contact matrix against the engine's own.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "contact_test.hpp"
#include "geometry.hpp"
#include "recorder.hpp"
#include "rng.hpp"
#include "scratch.hpp"
#include "support.hpp"
#include "synthetic.hpp"

namespace fs = std::filesystem;
using namespace silo;
using silo::test::analyse_file;
using silo::test::empty_frame;
using silo::test::silo_header;
using silo::test::write_trajectory;

namespace {

const fs::path dir = silo::test::scratch("analysis");

double gaussian(Rng& rng) { // Box-Muller
  const double u = 1.0 - rng.uniform(), v = rng.uniform();
  return std::sqrt(-2.0 * std::log(u)) * std::cos(2 * std::numbers::pi * v);
}

// Area of the disc between heights z0 < z1 relative to its centre, by circular segments (an
// independent formula: r^2 acos(h/r) - h sqrt(r^2 - h^2) above a chord at height h).
double strip(double r, double z0, double z1) {
  auto above = [&](double h) {
    if (h >= r) return 0.0;
    if (h <= -r) return std::numbers::pi * r * r;
    return r * r * std::acos(h / r) - h * std::sqrt(r * r - h * h);
  };
  return above(z0) - above(z1);
}

// Two particles at the window's centre that touch for the first 3 frames of every P, F frames.
std::vector<Frame> periodic_pair(const TrajectoryHeader& h, std::uint64_t P, std::uint64_t F) {
  const double d = 1e-3, xc = 25 * d, zc = 3 * d;
  std::vector<Frame> frames;
  for (std::uint64_t s = 0; s < F; ++s) {
    Frame f = empty_frame(2, s, h.dt);
    const double sep = (s % P) < 3 ? 0.999 * d : 1.5 * d;
    f.x = {xc - sep / 2, xc + sep / 2}, f.z = {zc, zc};
    frames.push_back(f);
  }
  return frames;
}

} // namespace

TEST_CASE("replay: a disc clipped by a rectangle, exactly", "[replay][geometry]") {
  const double r = 0.7, pi = std::numbers::pi;
  // Inside, outside, halves, quarters: exact to rounding.
  CHECK(disc_in_rect(0, 0, r, -1, 1, -1, 1) == Approx(pi * r * r).epsilon(1e-15));
  CHECK(disc_in_rect(5, 0, r, -1, 1, -1, 1) == 0.0);
  CHECK(disc_in_rect(0, 0, r, 0, 1, -1, 1) == Approx(pi * r * r / 2).epsilon(1e-14));
  CHECK(disc_in_rect(0, 0, r, 0, 1, 0, 1) == Approx(pi * r * r / 4).epsilon(1e-14));
  CHECK(disc_in_rect(0, 0, r, -1, 0, 0, 1) == Approx(pi * r * r / 4).epsilon(1e-14));
  // One edge: the circular segment; two edges at a corner: against a midpoint integration in
  // the angle x = r sin(theta), whose integrand is smooth (error O(h^2): below 1e-11 here).
  for (double h : {-0.6, -0.2, 0.1, 0.45, 0.69}) {
    INFO("edge at " << h);
    CHECK(disc_in_rect(0, 0, r, -1, 1, h, 1) ==
          Approx(strip(r, h, r)).epsilon(1e-13).margin(1e-15));
  }
  const double a = 0.3, b = -0.25; // rectangle [a, 1] x [b, 1]
  const int n = 200000;
  double num = 0;
  const double t0 = std::asin(a / r), t1 = std::numbers::pi / 2;
  for (int k = 0; k < n; ++k) {
    const double t = t0 + (t1 - t0) * (k + 0.5) / n;
    const double s = r * std::cos(t); // half-chord at x = r sin t
    num += std::max(0.0, s - std::max(b, -s)) * r * std::cos(t) * (t1 - t0) / n;
  }
  CHECK(disc_in_rect(0, 0, r, a, 1, b, 1) == Approx(num).epsilon(1e-10));
  // The lens of two overlapping discs against the same formula's symmetric case.
  const double dist = 1.3;
  const double half =
      r * r * std::acos(dist / 2 / r) - dist / 2 * std::sqrt(r * r - dist * dist / 4);
  CHECK(lens_area(r, r, dist) == Approx(2 * half).epsilon(1e-13));
  CHECK(lens_area(r, r, 2 * r) == 0.0);
  // Near tangency (overlap 1e-12 r) the lens keeps its relative precision: two segments of
  // depth t = delta / 2 and half-chord a, each (4/3) a t to leading order (next term O(t/r)).
  const double dist_t = 2 * r - 1e-12 * r, delta = 2 * r - dist_t; // the overlap as stored
  const double aa = std::sqrt(r * delta - delta * delta / 4);
  CHECK(lens_area(r, r, dist_t) / (4.0 / 3.0 * aa * delta) == Approx(1.0).epsilon(1e-9));
}

TEST_CASE("replay: a static hexagonal packing has phi = pi / (2 sqrt 3), clipped exactly",
          "[replay][phi]") {
  // Function level: a rectangle of whole lattice periods (a x a sqrt 3, two discs each) holds
  // exactly pi / (2 sqrt 3) of discs, wherever the lattice is shifted.
  const double r = 0.5, a = 2 * r, hz = a * std::sqrt(3.0) / 2;
  const double phi_hex = std::numbers::pi / (2 * std::sqrt(3.0));
  for (double shift : {0.0, 0.137, 0.5}) {
    const double W = 7 * a, H = 4 * 2 * hz;
    double area = 0;
    for (int j = -2; j < 12; ++j)
      for (int i = -2; i < 10; ++i)
        area += disc_in_rect(i * a + (j % 2 ? a / 2 : 0) + shift, j * hz + shift, r, 0, W, 0, H);
    CHECK(area / (W * H) == Approx(phi_hex).epsilon(1e-13));
  }
  // Analysis level: the square 6 d window over a lattice shifted sideways (rows cut by the
  // side edges; six whole periods across) and cut by the top edge. Exact expectation: each
  // row covers six discs' worth of the strip between z = 0 and z = D (segment formula).
  const double d = 1e-3, R = 0.5 * d, D = 6 * d, xc = 25 * d, hzr = d * std::sqrt(3.0) / 2;
  std::vector<double> xs, zs;
  for (int j = 0; j < 9; ++j)
    for (int i = -6; i < 6; ++i)
      xs.push_back(xc + (i + 0.31 + (j % 2 ? 0.5 : 0)) * d), zs.push_back(R + j * hzr);
  auto h = silo_header(xs.size());
  std::vector<Frame> frames;
  for (std::uint64_t s = 0; s < 50; ++s) {
    Frame f = empty_frame(xs.size(), s, h.dt);
    f.x = xs, f.z = zs;
    frames.push_back(f);
  }
  fs::create_directories(dir);
  const auto r1 = analyse_file(write_trajectory((dir / "hex.bin").string(), h, frames));
  double expect = 0;
  for (int j = 0; j < 9; ++j) expect += 6 * strip(R, -(R + j * hzr), D - (R + j * hzr));
  expect /= D * D;
  CHECK(r1.phi.mean == Approx(expect).epsilon(1e-12));
  CHECK(r1.phi.stderr_ == Approx(0.0).margin(1e-15)); // static: no fluctuation
  CHECK(r1.collisions == 0); // touching exactly is not in contact (strict test), and static
}

TEST_CASE("replay: two particles colliding periodically give the known Gamma and time lags",
          "[replay][collisions]") {
  // Period P frames, in contact for 3 frames at the start of each period, contact point at the
  // window's centre. Frame 0 is in contact but has no previous frame: not a collision.
  const std::uint64_t P = 20, F = 2000;
  auto h = silo_header(2);
  const std::vector<Frame> frames = periodic_pair(h, P, F);
  fs::create_directories(dir);
  const auto r = analyse_file(write_trajectory((dir / "pair.bin").string(), h, frames));
  const double fdt = h.dt;
  CHECK(r.collisions == F / P - 1);
  CHECK(r.flowing_seconds == Approx((F - 1) * fdt).epsilon(1e-12));
  CHECK(r.gamma.mean == Approx(double(F / P - 1) / ((F - 1) * fdt)).epsilon(1e-12));
  CHECK(r.gamma_per_d2 == Approx(r.gamma.mean / 36).epsilon(1e-12));
  // Per particle: every lag is one period, for both particles.
  REQUIRE(r.lags.size() == 2 * (F / P - 2));
  for (double l : r.lags) CHECK(l == Approx(P * fdt).epsilon(1e-9));
  REQUIRE(r.window_lags.size() == F / P - 2);
  CHECK(r.window_lag_mean.mean == Approx(P * fdt).epsilon(1e-9));
  CHECK(r.lag_mean.stderr_ == Approx(0).margin(1e-15));
  CHECK(r.single_frame_fraction == 0.0); // each contact lasts 3 frames
  // T_L* = T_L D^2 phi.
  CHECK(r.tl_star == Approx(P * fdt * 36 * r.phi.mean).epsilon(1e-9));
}

TEST_CASE("replay: a clogged interval is left out of the collision count", "[replay][collisions]") {
  // The same pair; a clog from t = 0.005 s (onset) detected at 0.006 s, arch removed then, the
  // next exit at 0.008 s: collisions in [0.005, 0.006) do not count.
  const std::uint64_t P = 20, F = 2000;
  auto h = silo_header(2);
  const std::vector<Frame> frames = periodic_pair(h, P, F);
  auto ev = [&](Event::Kind k, std::uint64_t step, double value) {
    Event e;
    e.kind = k, e.step = step, e.time = double(step) * h.dt, e.value = value;
    return e;
  };
  std::vector<Event> events = {
      ev(Event::Kind::exited, 100, 0), ev(Event::Kind::clog_onset, 600, 500 * h.dt),
      ev(Event::Kind::arch_removed, 600, 7), ev(Event::Kind::exited, 800, 0)};
  events[0].ids = {0}, events[3].ids = {1};
  const auto r = analyse_file(write_trajectory((dir / "clog.bin").string(), h, frames, events));
  // Collisions at steps 20, 40, ...; those at 500..580 (5) fall in the clog.
  CHECK(r.collisions == F / P - 1 - 5);
  CHECK(r.clogs == 1);
  REQUIRE(r.avalanches.size() == 1);
  CHECK(r.avalanches[0] == 7);
  CHECK(r.frames_flowing == F - 100);
  // Lags do not bridge the clog: the stretches hold the collisions at steps 20..480 (24) and
  // 600..1980 (70; the flow is back at the removal, step 600), so 23 + 69 lags, per particle
  // and for the window.
  CHECK(r.window_lags.size() == 23 + 69);
  CHECK(r.lags.size() == 2 * (23 + 69));
}

TEST_CASE("replay: a stride too coarse for the contacts is refused", "[replay][bad-input]") {
  // Contacts that last a single frame.
  auto h = silo_header(2, 6, 5);
  const double d = 1e-3, xc = 25 * d, zc = 3 * d;
  std::vector<Frame> frames;
  for (std::uint64_t k = 0; k < 400; ++k) {
    Frame f = empty_frame(2, 5 * k, h.dt);
    const double sep = k % 4 == 0 ? 0.999 * d : 1.5 * d;
    f.x = {xc - sep / 2, xc + sep / 2}, f.z = {zc, zc};
    frames.push_back(f);
  }
  const auto path = write_trajectory((dir / "coarse.bin").string(), h, frames);
  CHECK_THROWS_WITH(analyse_file(path), Catch::Contains("too coarse") &&
                                            Catch::Contains("100 % of the window's contacts"));
  AnalysisOptions opt;
  opt.allow_coarse_stride = true;
  const auto r = analyse_file(path, opt);
  CHECK(r.collisions == 99);
  CHECK(r.single_frame_fraction == 1.0);
  // A window larger than the silo, or than the recorded region, and no consecutive frames.
  opt.window_d = 60;
  CHECK_THROWS_WITH(analyse_file(path, opt), Catch::Contains("must fit in the silo"));
  opt.window_d = 8;
  CHECK_THROWS_WITH(analyse_file(path, opt), Catch::Contains("cover only the 6 d window") &&
                                                 Catch::Contains("record.window_d = 8"));
  auto h2 = silo_header(2);
  const auto one = write_trajectory((dir / "one.bin").string(), h2, {frames[0]});
  CHECK_THROWS_WITH(analyse_file(one), Catch::Contains("1 consecutive frames") &&
                                           Catch::Contains("record.consecutive_frames"));
}

TEST_CASE("replay: Welch spectrum: the sinusoid's peak and Parseval's identity", "[replay][psd]") {
  const double dt = 1e-4, A = 0.3;
  const std::size_t n = 9 * 512 / 2, seg = 512; // 8 half-overlapping segments
  const double f0 = 40 / (seg * dt);            // on bin 40
  Rng rng(7);
  std::vector<double> x(n);
  for (std::size_t k = 0; k < n; ++k)
    x[k] = 2.0 + A * std::sin(2 * std::numbers::pi * f0 * k * dt) + 0.05 * gaussian(rng);
  const Spectrum s = welch_psd(x, dt, seg);
  REQUIRE(s.segments == 8);
  CHECK(s.df == Approx(1 / (seg * dt)).epsilon(1e-15));
  // Parseval: sum psd df equals the windowed mean square over the window's mean square.
  double sum = 0;
  for (double p : s.psd) sum += p * s.df;
  CHECK(sum == Approx(s.parseval).epsilon(1e-12));
  // The power in the peak (Hann: three bins) is A^2 / 2; the noise adds 0.05^2 over all bins.
  const auto top = std::max_element(s.psd.begin(), s.psd.end()) - s.psd.begin();
  CHECK(s.frequency[std::size_t(top)] == Approx(f0).epsilon(1e-12));
  const double peak = (s.psd[39] + s.psd[40] + s.psd[41]) * s.df;
  CHECK(peak == Approx(A * A / 2).epsilon(0.02));
  CHECK(sum == Approx(A * A / 2 + 0.05 * 0.05).epsilon(0.02));
  const Peak pk = characteristic_frequency(s);
  CHECK(pk.found);
  CHECK(pk.frequency == Approx(f0).epsilon(1e-12));
  // White noise alone has no characteristic frequency.
  for (auto& v : x) v = gaussian(rng);
  CHECK_FALSE(characteristic_frequency(welch_psd(x, dt, seg)).found);
  // Through the analysis: the window-averaged velocity of 20 particles oscillates.
  auto h = silo_header(20);
  std::vector<Frame> frames;
  const double d = 1e-3, f1 = 1500; // Hz, on a bin of 1000-frame segments of 1e-5 s
  for (std::uint64_t st = 0; st < 4500; ++st) {
    Frame f = empty_frame(20, st, h.dt);
    for (std::size_t k = 0; k < 20; ++k) {
      f.x[k] = 22.5 * d + (k % 5) * 1.2 * d, f.z[k] = (1 + (k / 5) * 1.2) * d;
      f.vz[k] = -0.5 + 0.1 * std::sin(2 * std::numbers::pi * f1 * st * h.dt) + 0.01 * gaussian(rng);
    }
    frames.push_back(f);
  }
  const auto r = analyse_file(write_trajectory((dir / "sine.bin").string(), h, frames));
  CHECK(r.psd_vz.segment == 1000);
  CHECK(r.peak_vz.found);
  CHECK(r.peak_vz.frequency == Approx(f1).epsilon(1e-9));
  CHECK(r.vz_window.mean == Approx(-0.5).margin(1e-3));
}

TEST_CASE("replay: Gaussian velocities give a Gaussian PDF and moments", "[replay][pdf]") {
  // 50 particles, independent normal velocities (sd 0.1 m/s) in 2000 frames: 1e5 samples.
  auto h = silo_header(50);
  const double d = 1e-3;
  Rng rng(11);
  std::vector<Frame> frames;
  for (std::uint64_t st = 0; st < 2000; ++st) {
    Frame f = empty_frame(50, st, h.dt);
    for (std::size_t k = 0; k < 50; ++k) {
      f.x[k] = 22.3 * d + (k % 5) * 1.1 * d, f.z[k] = (0.6 + (k / 5) * 0.52) * d * 1.05;
      f.x[k] += (k / 5 % 2) * 0.55 * d;
      f.vx[k] = 0.1 * gaussian(rng), f.vz[k] = 0.1 * gaussian(rng);
    }
    frames.push_back(f);
  }
  const auto r = analyse_file(write_trajectory((dir / "gauss.bin").string(), h, frames));
  const auto& p = r.pdf_vx;
  const double N = p.m.n;
  REQUIRE(N == Approx(1e5).epsilon(0.01));
  // 3-sigma bounds of the sample moments of a normal sample.
  CHECK(std::fabs(p.m.sd - 0.1) < 3 * 0.1 / std::sqrt(2 * N));
  CHECK(std::fabs(p.m.skewness) < 3 * std::sqrt(6 / N));
  CHECK(std::fabs(p.m.kurtosis) < 3 * std::sqrt(24 / N));
  // The batch errors agree with the analytic ones (20 batches: within 3 x 1/sqrt(38)).
  CHECK(p.err.skewness == Approx(std::sqrt(6 / N)).epsilon(3 / std::sqrt(38.0)));
  CHECK(p.err.kurtosis == Approx(std::sqrt(24 / N)).epsilon(3 / std::sqrt(38.0)));
  // The histogram against the unit Gaussian: chi-square over the bins expecting >= 5.
  double chi2 = 0;
  int dof = 0;
  for (std::size_t b = 0; b < p.h.counts.size(); ++b) {
    const double lo = p.h.edges[b], hi = p.h.edges[b + 1];
    const double e = N * 0.5 * (std::erf(hi / std::sqrt(2.0)) - std::erf(lo / std::sqrt(2.0)));
    if (e < 5) continue;
    chi2 += (p.h.counts[b] - e) * (p.h.counts[b] - e) / e;
    ++dof;
  }
  INFO("chi2 " << chi2 << " over " << dof << " bins");
  CHECK(chi2 < dof + 3 * std::sqrt(2.0 * dof));
  // The temperature is (var vx + var vz) / 2 about each frame's mean: (n-1)/n of 0.01. Each
  // variance of 50 normal samples is uncertain by sqrt(2/49) of itself; the mean of 2 x 2000
  // of them by that over sqrt(4000): 3 of those.
  CHECK(r.temperature.mean ==
        Approx(0.01 * 49.0 / 50.0).epsilon(3 * std::sqrt(2.0 / 49.0) / std::sqrt(4000.0)));
}

TEST_CASE("replay: fits recover known parameters within 3 standard errors", "[replay][fit]") {
  Rng rng(5);
  auto check = [&](const Model& f, std::vector<double> x, std::vector<double> truth, double noise,
                   std::vector<double> p0) {
    std::vector<double> y, s;
    for (double v : x) {
      const double m = f(v, truth);
      s.push_back(noise * std::fabs(m));
      y.push_back(m + s.back() * gaussian(rng));
    }
    const FitResult r = fit(f, x, y, s, p0);
    CHECK(r.converged);
    CHECK(r.warning.empty());
    for (std::size_t k = 0; k < truth.size(); ++k) {
      INFO("parameter " << k << ": " << r.p[k] << " +- " << r.err[k] << ", truth " << truth[k]);
      CHECK(std::fabs(r.p[k] - truth[k]) < 3 * r.err[k]);
    }
  };
  const std::vector<double> D = {3, 4, 5, 6, 8, 10, 12, 15, 20, 25};
  check(saturating, D, {0.82, -0.25, 4.0}, 0.002, {0.8, -0.1, 2.0}); // phi(D)
  check(saturating, D, {700, 0.8, 5.0}, 0.01, {600, 0.5, 3.0});      // Gamma*(D)
  std::vector<double> Dm;
  for (double v : D) Dm.push_back(v * 1e-3);
  check(exit_velocity, Dm, {1.1}, 0.02, {1.0});                // V_c = sqrt(gamma g D)
  check(beverloo, D, {120, 1.6}, 0.02, {100, 1.0});            // Q = C (D - k)^(3/2)
  check(beverloo, D, {120, 1.6, 1.5}, 0.005, {100, 1.0, 1.4}); // free exponent
  // Two parameters that the data cannot separate: a warning, not a silent number.
  std::vector<double> y;
  for (double v : D) y.push_back(2 * v);
  const FitResult bad = fit([](double x, const std::vector<double>& p) { return p[0] * p[1] * x; },
                            D, y, {}, {1.0, 1.0});
  CHECK_FALSE(bad.warning.empty());
}

TEST_CASE("replay: block averaging of a correlated series", "[replay][errors]") {
  // AR(1) with rho = 0.9: the error of the mean is sd sqrt((1 + rho) / (1 - rho) / n), 4.36
  // times the naive one. Block averaging must find it within its own stated uncertainty
  // (about 1/sqrt(2 (blocks - 1))) plus the truncation bias of the finite block (2 tau / B).
  const double rho = 0.9;
  const std::size_t n = 1 << 18;
  Rng rng(3);
  std::vector<double> x(n);
  double v = 0;
  for (auto& e : x) e = v = rho * v + gaussian(rng);
  const double sd = 1 / std::sqrt(1 - rho * rho);
  const double truth = sd * std::sqrt((1 + rho) / (1 - rho) / double(n));
  const Estimate e = block_average(x);
  INFO("block " << e.block << ", blocks " << e.blocks << ", error " << e.stderr_ << ", truth "
                << truth);
  const double tol =
      3 / std::sqrt(2.0 * double(e.blocks - 1)) + 2 * (1 + rho) / (1 - rho) / double(e.block);
  CHECK(e.stderr_ == Approx(truth).epsilon(tol));
  CHECK(e.block > 1);
  CHECK(std::fabs(e.mean) < 3 * truth);
}

TEST_CASE("replay: the contact matrix equals the engine's in every frame", "[replay][contacts]") {
  // A small polydisperse pile falling into a box: the replay's contact set from the lossless
  // frames against the pairs of the engine's list that it treats as touching, every step.
  std::ostringstream os;
  os << "[time]\ndt = 1e-5\nsteps = 3000\n[output]\nevery_steps = 1\n";
  Rng rng(9);
  for (int k = 0; k < 60; ++k) {
    const double dia = 1e-3 * (0.9 + 0.2 * rng.uniform());
    os << "[[particles]]\ndiameter = " << dia << "\nposition = [" << (1.2e-3 * (k % 8) + 1e-3)
       << ", " << (1e-3 + 1.3e-3 * (k / 8)) << "]\nvelocity = [" << 0.1 * (rng.uniform() - 0.5)
       << ", " << -0.2 * rng.uniform() << "]\n";
  }
  os << "[[walls]]\ntype = \"plane\"\npoint = [0, 0]\nnormal = [0, 1]\n"
     << "[[walls]]\ntype = \"plane\"\npoint = [0, 0]\nnormal = [1, 0]\n"
     << "[[walls]]\ntype = \"plane\"\npoint = [0.0105, 0]\nnormal = [-1, 0]\n";
  const Scene s = silo::test::scene_from(os.str());
  World w = make_world(s);
  REQUIRE_FALSE(w.setup_forces().failed);
  std::vector<double> radius_by_id(w.particles().size());
  for (std::size_t k = 0; k < radius_by_id.size(); ++k)
    radius_by_id[w.particles().id[k]] = w.particles().radius[k];
  ContactFinder finder;
  std::vector<std::uint64_t> replay, engine;
  std::size_t frames_with_contacts = 0, mismatches = 0;
  for (int step = 0; step < 3000; ++step) {
    REQUIRE_FALSE(w.step().failed);
    if (step % 97 == 0) w.sort_by_cells(); // memory order must not matter
    const Frame f = capture(w);
    finder.find(f, radius_by_id, replay);
    const auto& p = w.particles();
    engine.clear();
    auto a = w.pairs().first(), b = w.pairs().second();
    for (std::size_t k = 0; k < w.pairs().size(); ++k)
      if (in_contact(p.x[a[k]] - p.x[b[k]], p.z[a[k]] - p.z[b[k]], p.radius[a[k]] + p.radius[b[k]]))
        engine.push_back(pair_key(p.id[a[k]], p.id[b[k]]));
    std::sort(engine.begin(), engine.end());
    frames_with_contacts += engine.empty() ? 0 : 1;
    mismatches += engine == replay ? 0 : 1;
  }
  CHECK(frames_with_contacts > 1000);
  CHECK(mismatches == 0);
}

TEST_CASE("replay: what cannot be estimated is undefined, not zero", "[replay][errors]") {
  // No samples: no mean; one block: a mean but no error; two blocks: both.
  const std::vector<double> none, one{2.0}, two{1.0, 3.0};
  CHECK(std::isnan(silo::block_average(none).mean));
  CHECK(std::isnan(silo::block_average(none).stderr_));
  CHECK(silo::block_average(one).mean == 2.0);
  CHECK(std::isnan(silo::block_average(one).stderr_));
  CHECK(silo::block_average(two, 1).stderr_ == Approx(1.0));
  // The ratio of sums: no events, no mean; events in one frame, no error.
  CHECK(std::isnan(
      silo::block_ratio(std::vector<double>{0.0, 0.0}, std::vector<double>{0.0, 0.0}).mean));
  const auto single = silo::block_ratio(std::vector<double>{4.0}, std::vector<double>{2.0});
  CHECK(single.mean == 2.0);
  CHECK(std::isnan(single.stderr_));
}
