#include "contact_kernels.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include "contact_test.hpp"
#include "hertz_mindlin.hpp"
#include "wall_geometry.hpp"

namespace silo {

namespace {
// The two models as one code: S (spatial) selects the quasi-2D model's 3-vectors, otherwise the
// planar model's (x, z) vectors and y spins. Everything below is written once for both.
template <bool S> using VecT = std::conditional_t<S, Vec3, Vec2>;
template <bool S> using SpinT = std::conditional_t<S, Vec3, double>;

template <bool S> inline VecT<S> position(const ParticleState& p, std::size_t i) {
  if constexpr (S)
    return {p.x[i], p.y[i], p.z[i]};
  else
    return {p.x[i], p.z[i]};
}
template <bool S> inline VecT<S> velocity(const ParticleState& p, std::size_t i) {
  if constexpr (S)
    return {p.vx[i], p.vy[i], p.vz[i]};
  else
    return {p.vx[i], p.vz[i]};
}
template <bool S> inline SpinT<S> spin(const ParticleState& p, std::size_t i) {
  if constexpr (S)
    return {p.wx[i], p.w[i], p.wz[i]};
  else
    return p.w[i];
}
// Shear histories: the pair list's (k) or a wall's (by particle).
template <bool S>
inline VecT<S> get(std::span<const double> x, std::span<const double> y, std::span<const double> z,
                   std::size_t k) {
  if constexpr (S)
    return {x[k], y[k], z[k]};
  else
    return {x[k], z[k]};
}
template <bool S>
inline void put(std::span<double> x, std::span<double> y, std::span<double> z, std::size_t k,
                VecT<S> v) {
  x[k] = v.x, z[k] = v.z;
  if constexpr (S) y[k] = v.y;
}
template <bool S>
inline void zero(std::span<double> x, std::span<double> y, std::span<double> z, std::size_t k) {
  x[k] = 0.0, z[k] = 0.0;
  if constexpr (S) y[k] = 0.0;
}
template <bool S> inline bool touching(VecT<S> d, double radsum) {
  if constexpr (S)
    return in_contact(d.x, d.y, d.z, radsum);
  else
    return in_contact(d.x, d.z, radsum);
}
// Adds a force and a torque to particle i.
template <bool S>
inline void add(const ParticleForces& f, std::size_t i, VecT<S> force, SpinT<S> torque) {
  f.fx[i] += force.x;
  f.fz[i] += force.z;
  if constexpr (S) {
    f.fy[i] += force.y;
    f.tx[i] += torque.x, f.t[i] += torque.y, f.tz[i] += torque.z;
  } else {
    f.t[i] += torque;
  }
}
// The contact law on candidate pair k: the one evaluation both pair kernels share. Updates
// (or, apart, forgets) the pair's shear; the torques are those on i and on j.
template <bool S> struct PairEval {
  bool touching = false;
  VecT<S> force;
  SpinT<S> ti{}, tj{};
  double ratio = 0.0; // delta / min(R_i, R_j)
};
template <bool S>
inline PairEval<S> evaluate_pair(const ContactLaw& law, const ParticleState& p, PairListView list,
                                 std::size_t k, double dt, bool update_shear) {
  PairEval<S> e;
  const std::uint32_t i = list.i[k], j = list.j[k];
  const VecT<S> d = position<S>(p, i) - position<S>(p, j);
  const double ri = p.radius[i], rj = p.radius[j];
  const double radsum = ri + rj;
  if (!touching<S>(d, radsum)) {
    // The history is forgotten when the pair stops overlapping.
    if (!law.keep_shear_until_rebuild) zero<S>(list.sx, list.sy, list.sz, k);
    return e;
  }
  const double r = std::sqrt(dot(d, d));
  const double rinv = 1.0 / r;
  const double delta = radsum - r;
  const double r_star = ri * rj / (ri + rj);
  const double mi = p.mass[i], mj = p.mass[j];
  const double m_star = mi * mj / (mi + mj);
  const double ci = ri - 0.5 * delta, cj = rj - 0.5 * delta;
  const VecT<S> v_rel = velocity<S>(p, i) - velocity<S>(p, j);
  const SpinT<S> w_lever = ci * spin<S>(p, i) + cj * spin<S>(p, j);
  VecT<S> shear = get<S>(list.sx, list.sy, list.sz, k);
  const auto c = hertz_mindlin<VecT<S>, SpinT<S>>(law, r_star, m_star, d, rinv, delta, v_rel,
                                                  w_lever, shear, update_shear, dt);
  put<S>(list.sx, list.sy, list.sz, k, shear);
  e.touching = true;
  e.force = c.force;
  e.ti = -ci * c.n_cross_ft;
  e.tj = -cj * c.n_cross_ft;
  e.ratio = delta / std::fmin(ri, rj);
  return e;
}

template <bool S> void count(ContactStats& stats, const PairEval<S>& e) {
  ++stats.contacts;
  if (!(e.ratio <= stats.max_overlap_ratio)) stats.max_overlap_ratio = e.ratio;
}

template <bool S>
ContactStats pair_forces_t(const ContactLaw& law, const ParticleState& p, PairListView list,
                           const ParticleForces& f, double dt, bool update_shear, Owned own) {
  ContactStats stats;
  for (std::size_t k = 0; k < list.i.size(); ++k) {
    const PairEval<S> e = evaluate_pair<S>(law, p, list, k, dt, update_shear);
    if (!e.touching) continue;
    const bool owns_i = own.has(list.i[k]);
    if (owns_i) add<S>(f, list.i[k], e.force, e.ti);
    if (own.has(list.j[k])) add<S>(f, list.j[k], -e.force, e.tj);
    if (owns_i) count(stats, e);
  }
  return stats;
}

// Where particle i touches the wall: the general definition (wall_geometry.hpp), or for the
// quasi-2D model's front and back walls the same arithmetic without the per-particle choice
// of the wall's kind (every particle is within their reach).
template <bool S> struct AnyWall {
  const Wall& wall;
  auto operator()(const ParticleState& p, std::size_t i) const {
    return wall_contact(wall, position<S>(p, i));
  }
};
struct Face {
  const Wall& wall;
  WallContact3 operator()(const ParticleState& p, std::size_t i) const {
    const double dist = (p.y[i] - wall.face_y) * wall.face_ny;
    return {{0.0, dist * wall.face_ny, 0.0}, dist};
  }
};

template <bool S, class Geometry>
ContactStats wall_forces_t(const ContactLaw& law, const Wall& wall, Geometry contact,
                           const ParticleState& p, std::span<const std::uint32_t> near,
                           const ShearView& s, const ParticleForces& f, double dt,
                           bool update_shear, std::span<double> out_fx, std::span<double> out_fz) {
  ContactStats stats;
  const bool out_x = !out_fx.empty(), out_z = !out_fz.empty();
  for (const std::size_t i : near) {
    const double ri = p.radius[i];
    const auto wc = contact(p, i);
    if (!wall_touches(wall, wc, ri)) {
      zero<S>(s.x, s.y, s.z, i);
      if (out_x) out_fx[i] = 0.0;
      if (out_z) out_fz[i] = 0.0;
      continue;
    }
    ++stats.contacts;
    if (!(wc.r > 0.0)) {
      // The centre reached or crossed the wall: no normal is defined. This is a numerical
      // failure (the engine stops on it), never a force.
      stats.max_overlap_ratio = std::numeric_limits<double>::infinity();
      continue;
    }
    const double rinv = 1.0 / wc.r;
    const double delta = ri - wc.r;
    const double ci = ri - 0.5 * delta;
    VecT<S> shear = get<S>(s.x, s.y, s.z, i);
    const auto c =
        hertz_mindlin<VecT<S>, SpinT<S>>(law, ri, p.mass[i], wc.d, rinv, delta, velocity<S>(p, i),
                                         ci * spin<S>(p, i), shear, update_shear, dt);
    put<S>(s.x, s.y, s.z, i, shear);
    add<S>(f, i, c.force, -ci * c.n_cross_ft);
    if (out_x) out_fx[i] = c.force.x;
    if (out_z) out_fz[i] = c.force.z;
    const double ratio = delta / ri;
    if (!(ratio <= stats.max_overlap_ratio)) stats.max_overlap_ratio = ratio;
  }
  return stats;
}

template <bool S> double shear_sq(const ShearView& s, std::size_t i) {
  const VecT<S> v = get<S>(s.x, s.y, s.z, i);
  return dot(v, v);
}
} // namespace

ContactStats pair_forces(const ContactLaw& law, const ParticleState& p, PairListView list,
                         const ParticleForces& f, double dt, bool update_shear, Owned own) {
  return p.spatial() ? pair_forces_t<true>(law, p, list, f, dt, update_shear, own)
                     : pair_forces_t<false>(law, p, list, f, dt, update_shear, own);
}

void forget_separated(const ParticleState& p, PairListView list) {
  for (std::size_t k = 0; k < list.i.size(); ++k) {
    const std::uint32_t i = list.i[k], j = list.j[k];
    const double radsum = p.radius[i] + p.radius[j];
    if (p.spatial()) {
      if (!touching<true>(position<true>(p, i) - position<true>(p, j), radsum))
        zero<true>(list.sx, list.sy, list.sz, k);
    } else if (!touching<false>(position<false>(p, i) - position<false>(p, j), radsum)) {
      zero<false>(list.sx, list.sy, list.sz, k);
    }
  }
}

ContactStats wall_forces(const ContactLaw& law, const Wall& wall, const ParticleState& p,
                         std::span<const std::uint32_t> near, const ShearView& s,
                         const ParticleForces& f, double dt, bool update_shear,
                         std::span<double> out_fx, std::span<double> out_fz) {
  if (!p.spatial())
    return wall_forces_t<false>(law, wall, AnyWall<false>{wall}, p, near, s, f, dt, update_shear,
                                out_fx, out_fz);
  if (wall.kind == Wall::Kind::face)
    return wall_forces_t<true>(law, wall, Face{wall}, p, near, s, f, dt, update_shear, out_fx,
                               out_fz);
  return wall_forces_t<true>(law, wall, AnyWall<true>{wall}, p, near, s, f, dt, update_shear,
                             out_fx, out_fz);
}

void wall_near_list(const Wall& wall, const ParticleState& p, double reach,
                    std::vector<std::uint32_t>& near, const ShearView& s,
                    std::span<double> out_fx) {
  // wall_contact()'s distance (its parts: wall_geometry.hpp) in a loop for each kind, on a copy
  // of the wall (which the stores below cannot alias, so that its parts stay in registers),
  // and for a segment only where a particle may be within reach: a rebuild lists every
  // particle against every wall, which took about a quarter of a rebuild on the LIGGGHTS
  // comparison's discharge with the kind tested and a root taken per particle.
  const Wall wl = wall;
  const std::size_t n = p.x.size();
  near.resize(n);
  std::size_t m = 0;
  const bool sp = p.spatial();
  auto list = [&](auto distance) {
    for (std::size_t i = 0; i < n; ++i) {
      const bool in = within_reach(distance(i), p.radius[i], reach);
      near[m] = std::uint32_t(i); // kept where in
      m += in;
      if (in) continue;
      // The others have no shear and no force from this wall.
      s.x[i] = 0.0, s.z[i] = 0.0;
      if (sp) s.y[i] = 0.0;
      if (!out_fx.empty()) out_fx[i] = 0.0;
    }
  };
  const double* x = p.x.data();
  const double* z = p.z.data();
  switch (wl.kind) {
  case Wall::Kind::face: {
    const double* y = p.y.data();
    list([&](std::size_t i) { return face_distance(wl, y[i]); });
    break;
  }
  case Wall::Kind::plane: // (a plane's distance in 3-D is the same: it extends along y)
    list([&](std::size_t i) { return plane_distance(wl, Vec2{x[i], z[i]}); });
    break;
  case Wall::Kind::segment: { // (and a strip's)
    const Vec2 ab = wl.b - wl.a;
    const double ab2 = dot(ab, ab);
    const double x0 = std::min(wl.a.x, wl.b.x), x1 = std::max(wl.a.x, wl.b.x);
    const double z0 = std::min(wl.a.z, wl.b.z), z1 = std::max(wl.a.z, wl.b.z);
    list([&](std::size_t i) {
      // Surely out of reach: a finite centre more than 2 (R + reach) outside the segment's box
      // (then the distance, however rounded, exceeds R + reach). A NaN or an infinity takes
      // the distance, which may be NaN, and so listed.
      const double e = 2.0 * (p.radius[i] + reach);
      if ((x[i] < x0 - e || x[i] > x1 + e || z[i] < z0 - e || z[i] > z1 + e) &&
          std::isfinite(x[i]) && std::isfinite(z[i]))
        return std::numeric_limits<double>::infinity();
      const Vec2 d = segment_offset(wl.a, ab, ab2, Vec2{x[i], z[i]});
      return std::sqrt(dot(d, d));
    });
    break;
  }
  }
  near.resize(m);
}

double pair_elastic_energy(const ContactLaw& law, const ParticleState& p, PairListView list,
                           std::size_t only) {
  double e = 0.0;
  const bool sp = p.spatial();
  for (std::size_t k = 0; k < list.i.size(); ++k) {
    const std::uint32_t i = list.i[k], j = list.j[k];
    if (only < p.x.size() && i != only && j != only) continue;
    const double dx = p.x[i] - p.x[j], dz = p.z[i] - p.z[j], dy = sp ? p.y[i] - p.y[j] : 0.0;
    const double ri = p.radius[i], rj = p.radius[j];
    if (!(sp ? in_contact(dx, dy, dz, ri + rj) : in_contact(dx, dz, ri + rj))) continue;
    const double delta = ri + rj - std::sqrt(dx * dx + dy * dy + dz * dz);
    const double sy = sp ? list.sy[k] : 0.0;
    e += contact_elastic_energy(law, ri * rj / (ri + rj), delta,
                                list.sx[k] * list.sx[k] + sy * sy + list.sz[k] * list.sz[k]);
  }
  return e;
}

double wall_elastic_energy(const ContactLaw& law, const Wall& wall, const ParticleState& p,
                           const ShearView& s, std::size_t only) {
  double e = 0.0;
  const bool one = only < p.x.size(), sp = p.spatial();
  for (std::size_t i = one ? only : 0; i < (one ? only + 1 : p.x.size()); ++i) {
    const double ri = p.radius[i];
    double r;
    bool touch;
    if (sp) {
      const auto wc = wall_contact(wall, position<true>(p, i));
      r = wc.r, touch = wall_touches(wall, wc, ri);
    } else {
      const auto wc = wall_contact(wall, position<false>(p, i));
      r = wc.r, touch = wall_touches(wall, wc, ri);
    }
    if (!touch || !(r > 0.0)) continue;
    e += contact_elastic_energy(law, ri, ri - r, sp ? shear_sq<true>(s, i) : shear_sq<false>(s, i));
  }
  return e;
}

double* ForceRows::take(std::size_t n, std::size_t w) {
  if (room_ < n * w) {
    store_.assign(n * w + 8, 0.0); // room to start at a 64-byte boundary
    const auto at = reinterpret_cast<std::uintptr_t>(store_.data());
    offset_ = ((64 - at % 64) % 64) / sizeof(double);
    room_ = n * w;
  }
  return store_.data() + offset_;
}

double* ForceRows::ready(std::size_t n, std::size_t w) {
  return room_ >= n * w && n > 0 ? store_.data() + offset_ : nullptr;
}

} // namespace silo
