// silo_replay on quasi-2D trajectories (spheres between front and back walls, format version
// 4): the packing fraction as the area of the union of the projected discs (DiscUnion, exact,
// against closed forms and an independent scanline integration), and contacts, collisions and
// contact points from the 3-D distance, on synthetic trajectories whose answers are known and
// against the engine's own contact set.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "contact_test.hpp"
#include "contacts.hpp"
#include "disc_union.hpp"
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
using silo::test::quasi2d;
using silo::test::silo_header;
using silo::test::write_trajectory;

namespace {

const fs::path dir = silo::test::scratch("quasi2d");
constexpr double pi = std::numbers::pi;

// The lens shared by two discs of radii a, b whose centres are s apart (|a - b| < s < a + b):
// the textbook closed form, independent of replay/geometry.hpp.
double lens(double a, double b, double s) {
  const double ca = (s * s + a * a - b * b) / (2 * s * a),
               cb = (s * s + b * b - a * a) / (2 * s * b);
  return a * a * std::acos(ca) + b * b * std::acos(cb) -
         0.5 * std::sqrt((-s + a + b) * (s + a - b) * (s - a + b) * (s + a + b));
}

// Gauss-Legendre nodes and weights on [-1, 1] (Newton on the three-term recurrence).
void gauss_legendre(int n, std::vector<double>& t, std::vector<double>& w) {
  t.resize(n), w.resize(n);
  for (int i = 0; i < n; ++i) {
    double x = std::cos(pi * (i + 0.75) / (n + 0.5)), dp = 1;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
        p0 = p1, p1 = p2;
      }
      dp = n * (x * p1 - p0) / (x * x - 1);
      const double step = p1 / dp;
      x -= step;
      if (std::fabs(step) < 1e-16) break;
    }
    t[i] = x, w[i] = 2 / ((1 - x * x) * dp * dp);
  }
}

// The same area by an independent method: horizontal scanlines, each line's covered length an
// exact 1-D union of the discs' chords clipped to [x0, x1], integrated over z piecewise. The
// pieces run between every z where that length is not smooth (the discs' tops and bottoms,
// the circles' intersection points, their crossings of x = x0 and x = x1); within a piece the
// length is a fixed signed sum of chord ends, made smooth at square-root ends by z = e0 + (e1 -
// e0) (1 - cos t) / 2, and integrated by Gauss-Legendre with `nodes` points.
double scanline_area(const std::vector<double>& x, const std::vector<double>& z,
                     const std::vector<double>& r, double x0, double x1, double z0, double z1,
                     int nodes = 32) {
  const std::size_t n = x.size();
  std::vector<double> ev = {z0, z1};
  for (std::size_t i = 0; i < n; ++i) {
    ev.push_back(z[i] - r[i]), ev.push_back(z[i] + r[i]);
    for (double X : {x0, x1})
      if (std::fabs(X - x[i]) < r[i]) {
        const double h = std::sqrt(r[i] * r[i] - (X - x[i]) * (X - x[i]));
        ev.push_back(z[i] - h), ev.push_back(z[i] + h);
      }
    for (std::size_t j = i + 1; j < n; ++j) {
      const double dx = x[j] - x[i], dz = z[j] - z[i], s = std::hypot(dx, dz);
      if (s >= r[i] + r[j] || s <= std::fabs(r[i] - r[j])) continue;
      const double a = (r[i] * r[i] - r[j] * r[j] + s * s) / (2 * s);
      const double h = std::sqrt(std::max(0.0, r[i] * r[i] - a * a));
      const double pz = z[i] + a * dz / s;
      ev.push_back(pz + h * dx / s), ev.push_back(pz - h * dx / s);
    }
  }
  std::sort(ev.begin(), ev.end());
  std::vector<double> t, w;
  gauss_legendre(nodes, t, w);
  std::vector<std::pair<double, double>> iv;
  auto length = [&](double zz) {
    iv.clear();
    for (std::size_t i = 0; i < n; ++i) {
      const double dz = zz - z[i];
      if (std::fabs(dz) >= r[i]) continue;
      const double h = std::sqrt(r[i] * r[i] - dz * dz);
      const double lo = std::max(x0, x[i] - h), hi = std::min(x1, x[i] + h);
      if (hi > lo) iv.push_back({lo, hi});
    }
    std::sort(iv.begin(), iv.end());
    double len = 0, a = 0, b = -INFINITY;
    for (const auto& [lo, hi] : iv) {
      if (lo > b) {
        if (b > a) len += b - a;
        a = lo, b = hi;
      } else {
        b = std::max(b, hi);
      }
    }
    if (b > a) len += b - a;
    return len;
  };
  double area = 0;
  for (std::size_t k = 0; k + 1 < ev.size(); ++k) {
    const double e0 = std::max(z0, ev[k]), e1 = std::min(z1, ev[k + 1]);
    if (e1 <= e0) continue;
    for (int q = 0; q < nodes; ++q) {
      const double th = 0.5 * pi * (t[q] + 1); // [0, pi]
      const double zz = e0 + 0.5 * (e1 - e0) * (1 - std::cos(th));
      area += w[q] * 0.5 * pi * length(zz) * 0.5 * (e1 - e0) * std::sin(th);
    }
  }
  return area;
}

double union_area(const std::vector<double>& x, const std::vector<double>& z,
                  const std::vector<double>& r, double x0, double x1, double z0, double z1) {
  DiscUnion u;
  u.build(x, z, r);
  return u.area_in_rect(x0, x1, z0, z1);
}

} // namespace

TEST_CASE("replay: the union of discs in a rectangle, against closed forms",
          "[replay][quasi2d][phi]") {
  // Rounding only: every expectation here is a closed form, so 1e-13 relative (some hundred
  // ulps of terms of order r^2 summed with the window-sized origin offsets).
  const double r = 0.5, big = 6.0; // the rectangle [0, 6] x [0, 6]
  // One disc inside, and clipped: disc_in_rect (quadrant integrals) is the closed form.
  CHECK(union_area({3}, {3}, {r}, 0, big, 0, big) == Approx(pi * r * r).epsilon(1e-14));
  const std::vector<std::pair<double, double>> at = {
      {0.2, 3.0}, {5.9, 0.1}, {3.0, 6.3}, {-0.3, -0.2}, {6.4, 3.0}};
  for (auto [cx, cz] : at) {
    INFO("disc at " << cx << ", " << cz);
    CHECK(union_area({cx}, {cz}, {r}, 0, big, 0, big) ==
          Approx(disc_in_rect(cx, cz, r, 0, big, 0, big)).epsilon(1e-13).margin(1e-15));
  }
  // Two overlapping discs inside: pi a^2 + pi b^2 - lens, equal and unequal radii.
  const std::vector<std::tuple<double, double, double>> pairs = {
      {r, r, 0.6}, {r, r, 0.999}, {0.5, 0.3, 0.45}, {0.5, 0.3, 0.25}};
  for (auto [a, b, s] : pairs) {
    INFO("radii " << a << ", " << b << " at " << s);
    const double want = pi * a * a + pi * b * b - lens(a, b, s);
    CHECK(union_area({2.0, 2.0 + s}, {3.0, 3.0}, {a, b}, 0, big, 0, big) ==
          Approx(want).epsilon(1e-13));
    // Turned by 37 degrees: the same.
    const double c = std::cos(0.646), sn = std::sin(0.646);
    CHECK(union_area({3.0, 3.0 + s * c}, {3.0, 3.0 + s * sn}, {a, b}, 0, big, 0, big) ==
          Approx(want).epsilon(1e-13));
  }
  // Two equal discs centred on the window's left edge: half of their union, by symmetry.
  CHECK(union_area({0.0, 0.0}, {3.0, 3.7}, {r, r}, 0, big, 0, big) ==
        Approx(0.5 * (2 * pi * r * r - lens(r, r, 0.7))).epsilon(1e-13));
  // Tangent discs: no overlap; a disc inside another; two identical discs; a rectangle inside
  // a disc.
  CHECK(union_area({2.0, 3.0}, {3.0, 3.0}, {r, r}, 0, big, 0, big) ==
        Approx(2 * pi * r * r).epsilon(1e-13));
  CHECK(union_area({3.0, 3.1}, {3.0, 3.05}, {r, 0.3}, 0, big, 0, big) ==
        Approx(pi * r * r).epsilon(1e-13));
  CHECK(union_area({3.0, 3.0}, {3.0, 3.0}, {r, r}, 0, big, 0, big) ==
        Approx(pi * r * r).epsilon(1e-13));
  CHECK(union_area({3.0, 3.0, 3.0}, {3.0, 3.0, 3.0}, {r, r, 0.2}, 0, big, 0, big) ==
        Approx(pi * r * r).epsilon(1e-13));
  CHECK(union_area({3.0}, {3.0}, {2.0}, 2.5, 3.5, 2.0, 4.0) == Approx(2.0).epsilon(1e-13));
  // A disc whose circle is covered all round by a ring of others while a hole of their union
  // remains inside it: the disc itself fills the hole (the oracle below decides).
  std::vector<double> hx = {3}, hz = {3}, hr = {0.5};
  for (int k = 0; k < 8; ++k)
    hx.push_back(3 + 0.5 * std::cos(k * pi / 4)), hz.push_back(3 + 0.5 * std::sin(k * pi / 4)),
        hr.push_back(0.25);
  const double ring = union_area(hx, hz, hr, 0, big, 0, big);
  CHECK(ring == Approx(scanline_area(hx, hz, hr, 0, big, 0, big)).epsilon(1e-11));
  CHECK(ring > pi * 0.5 * 0.5);
  // Cut through the middle: the edge x = 3 runs inside the hidden disc where no ring disc
  // covers it (|z - 3| < 0.25 - ...), so its chord must count there.
  CHECK(union_area(hx, hz, hr, 3, big, 0, big) ==
        Approx(scanline_area(hx, hz, hr, 3, big, 0, big)).epsilon(1e-11));
  CHECK(union_area(hx, hz, hr, 3, big, 0, big) == Approx(0.5 * ring).epsilon(1e-12));
  // The scanline oracle on the closed forms above (its own error: see the next test).
  CHECK(scanline_area({2.0, 2.6}, {3.0, 3.0}, {r, r}, 0, big, 0, big) ==
        Approx(2 * pi * r * r - lens(r, r, 0.6)).epsilon(1e-11));
  CHECK(scanline_area({0.2}, {5.9}, {r}, 0, big, 0, big) ==
        Approx(disc_in_rect(0.2, 5.9, r, 0, big, 0, big)).epsilon(1e-11));
}

TEST_CASE("replay: the union of many overlapping discs equals a scanline integration",
          "[replay][quasi2d][phi]") {
  // Random crowds of discs (radii 0.2-0.8, many multiple overlaps, cut by every edge of the
  // rectangle and its corners) against the scanline integration. The oracle's own error: its
  // quadrature converges geometrically on its smooth pieces; 32 against 64 nodes per piece
  // differ by below 1e-13 of the area here (checked below), and the two methods agreed within
  // 1e-14 relative on every trial when this was written: 1e-12 leaves a wide margin for
  // rounding, while a missed or doubled sliver of 1e-11 of the area would fail.
  Rng rng(21);
  for (int trial = 0; trial < 12; ++trial) {
    const std::size_t n = 5 + 6 * std::size_t(trial);
    std::vector<double> x(n), z(n), r(n);
    for (std::size_t k = 0; k < n; ++k)
      x[k] = -1 + 8 * rng.uniform(), z[k] = -1 + 8 * rng.uniform(),
      r[k] = 0.2 + 0.6 * rng.uniform();
    const double x0 = 0, x1 = 6, z0 = 0.3, z1 = 5.5;
    const double exact = union_area(x, z, r, x0, x1, z0, z1);
    const double s32 = scanline_area(x, z, r, x0, x1, z0, z1, 32);
    const double s64 = scanline_area(x, z, r, x0, x1, z0, z1, 64);
    INFO("trial " << trial << ": " << n << " discs, union " << exact << ", relative difference "
                  << (exact - s64) / s64 << " from the scanline (64 nodes), which differs by "
                  << (s32 - s64) / s64 << " with 32 nodes");
    CHECK(std::fabs(s32 - s64) < 1e-13 * s64);
    CHECK(exact == Approx(s64).epsilon(1e-12));
    // Additivity: the rectangle cut in four.
    DiscUnion u;
    u.build(x, z, r);
    const double xm = 2.2, zm = 3.1;
    const double parts = u.area_in_rect(x0, xm, z0, zm) + u.area_in_rect(xm, x1, z0, zm) +
                         u.area_in_rect(x0, xm, zm, z1) + u.area_in_rect(xm, x1, zm, z1);
    CHECK(parts == Approx(exact).epsilon(1e-12));
  }
  // Pairs given explicitly (the analysis passes the contact finder's projected pairs): the same
  // result as the all-pairs build, extra non-overlapping pairs and reversed order included.
  std::vector<double> x = {1, 1.7, 2.2, 4, 1.3}, z = {1, 1.2, 1.1, 4, 1.8},
                      r = {0.5, 0.4, 0.5, 0.5, 0.6};
  std::vector<std::uint32_t> a = {1, 0, 2, 3, 4, 4, 1}, b = {0, 2, 1, 0, 0, 1, 4};
  DiscUnion u;
  u.build(x.data(), z.data(), r.data(), x.size(), a.data(), b.data(), a.size());
  CHECK(u.area_in_rect(0, 6, 0, 6) == Approx(union_area(x, z, r, 0, 6, 0, 6)).epsilon(1e-14));
  // Built for a region only (the discs beyond it get no arcs): the same inside it.
  u.build(x.data(), z.data(), r.data(), x.size(), a.data(), b.data(), a.size(), {1.5, 3, 0, 6});
  CHECK(u.area_in_rect(1.5, 3, 0.5, 6) ==
        Approx(union_area(x, z, r, 1.5, 3, 0.5, 6)).epsilon(1e-14));
}

TEST_CASE("replay: quasi2d phi is the union of the projected discs in the window",
          "[replay][quasi2d][phi]") {
  // Static frames, depth 3 d: pair A inside the window, projected centres 0.6 d apart, at y =
  // -+0.8 d (3-D distance 1.71 d: not touching, as spheres in a deep cell pass in front of each
  // other); pair B the same 0.7 d apart, centred on the window's left edge. phi = (2 disc
  // areas - lens A + half of (2 disc areas - lens B)) / D^2: closed forms, so only rounding
  // (1e-12 relative).
  const double d = 1e-3, R = 0.5 * d, D = 6 * d, x0 = 22 * d;
  auto h = quasi2d(silo_header(4), 3.0);
  std::vector<Frame> frames;
  for (std::uint64_t s = 0; s < 40; ++s) {
    Frame f = empty_frame(4, s, h.dt, true);
    f.x = {25 * d, 25.6 * d, x0, x0};
    f.z = {3 * d, 3 * d, 2 * d, 2.7 * d};
    f.y = {-0.8 * d, 0.8 * d, 0.8 * d, -0.8 * d};
    frames.push_back(f);
  }
  fs::create_directories(dir);
  const auto r = analyse_file(write_trajectory((dir / "phi.bin").string(), h, frames));
  const double disc = pi * R * R;
  const double want = (2 * disc - lens(R, R, 0.6 * d) + 0.5 * (2 * disc - lens(R, R, 0.7 * d)));
  CHECK(r.g.quasi2d());
  CHECK(r.g.depth_d == 3.0);
  CHECK(r.phi.mean == Approx(want / (D * D)).epsilon(1e-12));
  CHECK(r.collisions == 0);
  // The profiles (bins of d/2 x 1 d over x0..x1, z from -d/2) hold the same area: layers 0..5
  // cover z in [-0.5, 5.5] d, which holds both pairs.
  double binned = 0;
  for (const auto& row : r.profiles.rows) binned += row[5] * 0.5 * d * d;
  CHECK(binned == Approx(want).epsilon(1e-12));
}

TEST_CASE("replay: quasi2d contacts use the 3-D distance", "[replay][quasi2d][contacts]") {
  // Depth 1.1 d, y = -+0.05 d (dy = 0.1 d). Pair P (ids 0, 1): projected centres 0.997 d apart,
  // so the projected discs overlap, but the 3-D distance is sqrt(0.997^2 + 0.1^2) d = 1.002 d:
  // no contact. Pair Q (ids 2, 3): 0.99 d apart in x-z, 0.995 d in 3-D: a contact. Each pair
  // takes that configuration for the first 3 frames of every P frames and is 1.5 d apart
  // otherwise: Q collides F/P - 1 times (frame 0 has no previous frame), P never. A planar
  // (x-z) test would count both.
  const double d = 1e-3, zc = 3 * d;
  const std::uint64_t P = 20, F = 2000;
  auto h = quasi2d(silo_header(4), 1.1);
  auto frame = [&](std::uint64_t s) {
    Frame f = empty_frame(4, s, h.dt, true);
    const bool near = s % P < 3;
    const double sp = near ? 0.997 * d : 1.5 * d, sq = near ? 0.99 * d : 1.5 * d;
    f.x = {23 * d - sp / 2, 23 * d + sp / 2, 27 * d - sq / 2, 27 * d + sq / 2};
    f.z = {zc, zc, zc, zc};
    f.y = {-0.05 * d, 0.05 * d, 0.05 * d, -0.05 * d};
    return f;
  };
  // One frame, directly: the contact matrix holds Q only; the projected pairs both.
  ContactFinder finder;
  std::vector<std::uint64_t> keys;
  finder.find(frame(0), h.radius, keys, true);
  REQUIRE(keys.size() == 1);
  CHECK(keys[0] == pair_key(2, 3));
  CHECK(finder.projected_first().size() == 2);
  // The same frame read as planar (no y): both pairs touch in x-z.
  Frame flat = frame(0);
  flat.resize(4, false, false);
  finder.find(flat, h.radius, keys);
  CHECK(keys.size() == 2);
  std::vector<Frame> frames;
  for (std::uint64_t s = 0; s < F; ++s) frames.push_back(frame(s));
  fs::create_directories(dir);
  const auto r = analyse_file(write_trajectory((dir / "contacts.bin").string(), h, frames));
  CHECK(r.collisions == F / P - 1);
  // Per particle: lags only for ids 2 and 3, one period each.
  REQUIRE(r.lags.size() == 2 * (F / P - 2));
  for (double l : r.lags) CHECK(l == Approx(P * h.dt).epsilon(1e-9));
}

TEST_CASE("replay: a quasi2d collision belongs to the window by its 3-D contact point",
          "[replay][quasi2d][collisions]") {
  // Unequal spheres (radii 0.6 d below, 0.4 d above) straddling the window's top edge z = D =
  // 6 d, 0.9 d apart in z and 0.3 d in y. The 3-D contact point (on the 3-D line of centres at
  // R_a - delta/2 from a) lies at z = 5.9974 d, inside; the one of the projected discs would
  // be at 6.0025 d, outside. Periodic as above: F/P - 1 collisions in the window.
  const double d = 1e-3, xc = 25 * d, za = 6 * d - 0.5475 * d;
  const std::uint64_t P = 20, F = 600;
  auto h = quasi2d(silo_header(2), 2.0);
  h.radius = {0.6 * d, 0.4 * d};
  std::vector<Frame> frames;
  for (std::uint64_t s = 0; s < F; ++s) {
    Frame f = empty_frame(2, s, h.dt, true);
    f.x = {xc, xc};
    f.z = {za, za + (s % P < 3 ? 0.9 * d : 1.5 * d)};
    f.y = {-0.15 * d, 0.15 * d};
    frames.push_back(f);
  }
  const Point3 p = contact_point(xc, -0.15 * d, za, 0.6 * d, xc, 0.15 * d, za + 0.9 * d, 0.4 * d);
  REQUIRE(p.z < 6 * d);
  REQUIRE(contact_point(xc, za, 0.6 * d, xc, za + 0.9 * d, 0.4 * d).z > 6 * d);
  fs::create_directories(dir);
  const auto r = analyse_file(write_trajectory((dir / "point.bin").string(), h, frames));
  CHECK(r.collisions == F / P - 1);
}

TEST_CASE("replay: quasi2d velocity statistics are in-plane, with v_y beside them",
          "[replay][quasi2d][pdf]") {
  // v_y does not enter the temperature (in-plane: (var v_x + var v_z) / 2) and has its own PDF.
  const double d = 1e-3;
  auto h = quasi2d(silo_header(10), 1.1);
  std::vector<Frame> frames;
  for (std::uint64_t s = 0; s < 200; ++s) {
    Frame f = empty_frame(10, s, h.dt, true);
    for (std::size_t k = 0; k < 10; ++k) {
      f.x[k] = 23 * d + double(k % 5) * 1.2 * d, f.z[k] = (1 + double(k / 5) * 1.5) * d;
      f.vx[k] = (k % 2 ? 0.1 : -0.1), f.vy[k] = (s % 2 ? 0.3 : -0.3);
    }
    frames.push_back(f);
  }
  fs::create_directories(dir);
  const auto r = analyse_file(write_trajectory((dir / "vy.bin").string(), h, frames));
  CHECK(r.temperature.mean == Approx(0.5 * 0.01).epsilon(1e-12));
  CHECK(r.pdf_vy.m.n == 2000);
  CHECK(r.pdf_vy.m.sd == Approx(0.3).epsilon(1e-3)); // sample sd of +-0.3: 0.3 sqrt(n/(n-1))
  CHECK(r.pdf_vx.m.sd == Approx(0.1).epsilon(1e-3));
}

TEST_CASE("replay: the quasi2d contact matrix equals the engine's in every frame",
          "[replay][quasi2d][contacts]") {
  // A small polydisperse pile of spheres between the front and back walls, falling into a box:
  // the replay's contact set (3-D test on the frames) against the pairs of the engine's list
  // that it treats as touching, every step. Pairs whose projections overlap without touching
  // occur (spheres at different y), so an x-z test would not pass.
  std::ostringstream os;
  os << "model = \"quasi2d\"\ndepth_d = 1.1\n[time]\ndt = 1e-5\nsteps = 3000\n[output]\n"
        "every_steps = 1\n";
  Rng rng(13);
  for (int k = 0; k < 60; ++k) {
    const double dia = 1e-3 * (0.9 + 0.2 * rng.uniform());
    // Depth 1.1 x the largest diameter (at most 1.1 mm): |y| + r stays inside it.
    const double y = (0.6e-3 - 0.5 * dia) * (2 * rng.uniform() - 1);
    os << "[[particles]]\ndiameter = " << dia << "\nposition = [" << (1.2e-3 * (k % 8) + 1e-3)
       << ", " << y << ", " << (1e-3 + 1.3e-3 * (k / 8)) << "]\nvelocity = ["
       << 0.1 * (rng.uniform() - 0.5) << ", " << 0.02 * (rng.uniform() - 0.5) << ", "
       << -0.2 * rng.uniform() << "]\n";
  }
  os << "[[walls]]\ntype = \"plane\"\npoint = [0, 0]\nnormal = [0, 1]\n"
     << "[[walls]]\ntype = \"plane\"\npoint = [0, 0]\nnormal = [1, 0]\n"
     << "[[walls]]\ntype = \"plane\"\npoint = [0.0105, 0]\nnormal = [-1, 0]\n";
  const Scene s = silo::test::scene_from(os.str());
  REQUIRE(s.quasi2d());
  World w = make_world(s);
  REQUIRE_FALSE(w.setup_forces().failed);
  std::vector<double> radius_by_id(w.particles().size());
  for (std::size_t k = 0; k < radius_by_id.size(); ++k)
    radius_by_id[w.particles().id[k]] = w.particles().radius[k];
  ContactFinder finder;
  std::vector<std::uint64_t> replay, engine;
  std::size_t frames_with_contacts = 0, mismatches = 0, projected_only = 0;
  for (int step = 0; step < 3000; ++step) {
    REQUIRE_FALSE(w.step().failed);
    if (step % 97 == 0) w.sort_by_cells(); // memory order must not matter
    const Frame f = capture(w);
    REQUIRE(f.y.size() == f.size());
    finder.find(f, radius_by_id, replay, true);
    projected_only += finder.projected_first().size() - replay.size();
    const auto& p = w.particles();
    engine.clear();
    auto a = w.pairs().first(), b = w.pairs().second();
    for (std::size_t k = 0; k < w.pairs().size(); ++k)
      if (in_contact(p.x[a[k]] - p.x[b[k]], p.y[a[k]] - p.y[b[k]], p.z[a[k]] - p.z[b[k]],
                     p.radius[a[k]] + p.radius[b[k]]))
        engine.push_back(pair_key(p.id[a[k]], p.id[b[k]]));
    std::sort(engine.begin(), engine.end());
    frames_with_contacts += engine.empty() ? 0 : 1;
    mismatches += engine == replay ? 0 : 1;
  }
  CHECK(frames_with_contacts > 1000);
  CHECK(mismatches == 0);
  CHECK(projected_only > 0);
}
