#pragma once
// Exact areas for the packing fraction: a disc clipped by an axis-aligned rectangle, and the
// lens shared by two overlapping discs.
#include <algorithm>
#include <cmath>
#include <numbers>

namespace silo {

namespace detail {
// Area of the disc x^2 + z^2 <= r^2 left of x = t (t clamped to [-r, r]) and below the x axis:
// the integral of sqrt(r^2 - X^2) from -r to t.
inline double half_disc_left(double r, double t) {
  t = std::clamp(t, -r, r);
  const double s = std::sqrt(std::max(0.0, r * r - t * t));
  return 0.5 * (t * s + r * r * std::asin(t / r)) + 0.25 * std::numbers::pi * r * r;
}
// Area of the disc of radius r centred at the origin with X <= x and Z <= z.
inline double disc_quadrant(double r, double x, double z) {
  if (x <= -r || z <= -r) return 0.0;
  const double xc = std::min(x, r);
  const double a = z >= r ? 0.0 : std::sqrt(r * r - z * z); // |X| < a: the line z cuts the disc
  const double lo = -a, hi = std::min(a, xc);
  const double inner = hi > lo ? half_disc_left(r, hi) - half_disc_left(r, lo) : 0.0;
  const double len = hi > lo ? hi - lo : 0.0;
  if (z >= 0.0) return 2.0 * half_disc_left(r, xc) - inner + z * len;
  return inner + z * len;
}
} // namespace detail

// Area of the disc (centre cx, cz, radius r) inside [x0, x1] x [z0, z1].
inline double disc_in_rect(double cx, double cz, double r, double x0, double x1, double z0,
                           double z1) {
  if (cx + r <= x0 || cx - r >= x1 || cz + r <= z0 || cz - r >= z1) return 0.0;
  if (cx - r >= x0 && cx + r <= x1 && cz - r >= z0 && cz + r <= z1) return std::numbers::pi * r * r;
  using detail::disc_quadrant;
  const double a = x0 - cx, b = x1 - cx, c = z0 - cz, d = z1 - cz;
  const double v = disc_quadrant(r, b, d) - disc_quadrant(r, a, d) - disc_quadrant(r, b, c) +
                   disc_quadrant(r, a, c);
  return std::clamp(v, 0.0, std::numbers::pi * r * r);
}

// Area of the circular segment of a disc of radius r cut off by a chord at depth t (0 <= t <=
// 2 r) from its rim: r^2 (theta - sin theta) / 2 for the central angle theta, with a series for
// small angles so that shallow segments keep their relative precision.
inline double segment_area(double r, double t) {
  t = std::clamp(t, 0.0, 2 * r);
  const double half_chord = std::sqrt(t * (2 * r - t));
  const double theta = 2 * std::atan2(half_chord, r - t);
  double tms;
  if (theta < 1e-2) {
    const double t2 = theta * theta;
    tms = theta * t2 / 6 * (1 - t2 / 20 * (1 - t2 / 42 * (1 - t2 / 72)));
  } else {
    tms = theta - std::sin(theta);
  }
  return 0.5 * r * r * tms;
}

// Area shared by two discs of radii r1, r2 whose centres are dist apart: the two segments cut
// by the common chord, their depths computed from the overlap delta = r1 + r2 - dist directly.
inline double lens_area(double r1, double r2, double dist) {
  const double delta = r1 + r2 - dist;
  if (delta <= 0.0) return 0.0;
  const double rmin = std::min(r1, r2);
  if (dist <= std::fabs(r1 - r2)) return std::numbers::pi * rmin * rmin;
  const double t1 = delta * (r2 - r1 + dist) / (2 * dist); // depth of disc 1's segment
  const double t2 = delta * (r1 - r2 + dist) / (2 * dist);
  return segment_area(r1, t1) + segment_area(r2, t2);
}

} // namespace silo
