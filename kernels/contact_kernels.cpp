#include "contact_kernels.hpp"

#include <cmath>
#include <limits>

#include "contact_test.hpp"
#include "hertz_mindlin.hpp"
#include "wall_geometry.hpp"

namespace silo {

namespace {
// The contact law on candidate pair k: the one evaluation both pair kernels share. Updates
// (or, apart, forgets) the pair's shear; the torques are those on i and on j.
struct PairEval {
  bool touching = false;
  Vec2 force;
  double ti = 0.0, tj = 0.0, ratio = 0.0; // ratio: delta / min(R_i, R_j)
};
inline PairEval evaluate_pair(const ContactLaw& law, const PlanarState& p, PairListView list,
                              std::size_t k, double dt, bool update_shear) {
  PairEval e;
  const std::uint32_t i = list.i[k], j = list.j[k];
  const Vec2 d{p.x[i] - p.x[j], p.z[i] - p.z[j]};
  const double ri = p.radius[i], rj = p.radius[j];
  const double radsum = ri + rj;
  if (!in_contact(d.x, d.z, radsum)) {
    if (!law.keep_shear_until_rebuild) {
      list.sx[k] = 0.0; // the history is forgotten when the pair stops overlapping
      list.sz[k] = 0.0;
    }
    return e;
  }
  const double r = std::sqrt(dot(d, d));
  const double rinv = 1.0 / r;
  const double delta = radsum - r;
  const double r_star = ri * rj / (ri + rj);
  const double mi = p.mass[i], mj = p.mass[j];
  const double m_star = mi * mj / (mi + mj);
  const double ci = ri - 0.5 * delta, cj = rj - 0.5 * delta;
  const Vec2 v_rel{p.vx[i] - p.vx[j], p.vz[i] - p.vz[j]};
  const double w_lever = ci * p.w[i] + cj * p.w[j];
  Vec2 shear{list.sx[k], list.sz[k]};
  const auto c = hertz_mindlin<Vec2, double>(law, r_star, m_star, d, rinv, delta, v_rel, w_lever,
                                             shear, update_shear, dt);
  list.sx[k] = shear.x;
  list.sz[k] = shear.z;
  e.touching = true;
  e.force = c.force;
  e.ti = -ci * c.n_cross_ft;
  e.tj = -cj * c.n_cross_ft;
  e.ratio = delta / std::fmin(ri, rj);
  return e;
}

void count(ContactStats& stats, const PairEval& e) {
  ++stats.contacts;
  if (!(e.ratio <= stats.max_overlap_ratio)) stats.max_overlap_ratio = e.ratio;
}
} // namespace

ContactStats pair_forces(const ContactLaw& law, const PlanarState& p, PairListView list,
                         const PlanarForces& f, double dt, bool update_shear) {
  ContactStats stats;
  for (std::size_t k = 0; k < list.i.size(); ++k) {
    const PairEval e = evaluate_pair(law, p, list, k, dt, update_shear);
    if (!e.touching) continue;
    const std::uint32_t i = list.i[k], j = list.j[k];
    f.fx[i] += e.force.x;
    f.fz[i] += e.force.z;
    f.fx[j] += -e.force.x;
    f.fz[j] += -e.force.z;
    f.t[i] += e.ti;
    f.t[j] += e.tj;
    count(stats, e);
  }
  return stats;
}

ContactStats pair_results(const ContactLaw& law, const PlanarState& p, PairListView list,
                          const PairResults& out, std::size_t begin, std::size_t end, double dt,
                          bool update_shear) {
  ContactStats stats;
  for (std::size_t k = begin; k < end; ++k) {
    PairSlot& si = out.slots[out.slot_of[2 * k]];
    PairSlot& sj = out.slots[out.slot_of[2 * k + 1]];
    const PairEval e = evaluate_pair(law, p, list, k, dt, update_shear);
    if (!e.touching) {
      si.touching = sj.touching = 0;
      continue;
    }
    si = {e.force.x, e.force.z, e.ti, 1};
    sj = {-e.force.x, -e.force.z, e.tj, 1};
    count(stats, e);
  }
  return stats;
}

void pair_incidence(std::span<const std::uint32_t> i, std::span<const std::uint32_t> j,
                    std::size_t particles, std::vector<std::uint32_t>& start,
                    std::vector<std::uint32_t>& slot_of) {
  start.assign(particles + 1, 0);
  for (std::size_t k = 0; k < i.size(); ++k) ++start[i[k] + 1], ++start[j[k] + 1];
  for (std::size_t q = 0; q < particles; ++q) start[q + 1] += start[q];
  slot_of.resize(2 * i.size());
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (std::size_t k = 0; k < i.size(); ++k) { // ascending k: each particle's slots in order
    slot_of[2 * k] = fill[i[k]]++;
    slot_of[2 * k + 1] = fill[j[k]]++;
  }
}

void accumulate_pairs(std::span<const std::uint32_t> start, std::span<const PairSlot> slots,
                      const PlanarForces& f, std::size_t begin, std::size_t end) {
  for (std::size_t q = begin; q < end; ++q) {
    double fx = 0.0, fz = 0.0, t = 0.0;
    for (std::uint32_t s = start[q]; s < start[q + 1]; ++s) {
      const PairSlot& e = slots[s];
      if (!e.touching) continue;
      fx += e.fx, fz += e.fz, t += e.t;
    }
    f.fx[q] = fx, f.fz[q] = fz, f.t[q] = t;
  }
}

void forget_separated(const PlanarState& p, PairListView list) {
  for (std::size_t k = 0; k < list.i.size(); ++k) {
    const std::uint32_t i = list.i[k], j = list.j[k];
    if (!in_contact(p.x[i] - p.x[j], p.z[i] - p.z[j], p.radius[i] + p.radius[j]))
      list.sx[k] = 0.0, list.sz[k] = 0.0;
  }
}

ContactStats wall_forces(const ContactLaw& law, const Wall& wall, const PlanarState& p,
                         std::span<const std::uint32_t> near, std::span<double> sx,
                         std::span<double> sz, const PlanarForces& f, double dt, bool update_shear,
                         std::span<double> out_fx, std::span<double> out_fz) {
  ContactStats stats;
  const bool out_x = !out_fx.empty(), out_z = !out_fz.empty();
  for (const std::size_t i : near) {
    const double ri = p.radius[i];
    const WallContact wc = wall_contact(wall, Vec2{p.x[i], p.z[i]});
    if (!wall_touches(wall, wc, ri)) {
      sx[i] = 0.0;
      sz[i] = 0.0;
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
    Vec2 shear{sx[i], sz[i]};
    const auto c =
        hertz_mindlin<Vec2, double>(law, ri, p.mass[i], wc.d, rinv, delta, Vec2{p.vx[i], p.vz[i]},
                                    ci * p.w[i], shear, update_shear, dt);
    sx[i] = shear.x;
    sz[i] = shear.z;
    f.fx[i] += c.force.x;
    f.fz[i] += c.force.z;
    f.t[i] += -ci * c.n_cross_ft;
    if (out_x) out_fx[i] = c.force.x;
    if (out_z) out_fz[i] = c.force.z;
    const double ratio = delta / ri;
    if (!(ratio <= stats.max_overlap_ratio)) stats.max_overlap_ratio = ratio;
  }
  return stats;
}

void wall_near_list(const Wall& wall, const PlanarState& p, double reach,
                    std::vector<std::uint32_t>& near, std::span<double> sx, std::span<double> sz,
                    std::span<double> out_fx) {
  near.clear();
  for (std::size_t i = 0; i < p.x.size(); ++i) {
    const WallContact wc = wall_contact(wall, Vec2{p.x[i], p.z[i]});
    // Kept unless surely apart (NaN and a centre behind a plane are kept: the kernel reports
    // them); the others have no shear and no force from this wall.
    if (!(wc.r > p.radius[i] + reach)) {
      near.push_back(std::uint32_t(i));
    } else {
      sx[i] = 0.0, sz[i] = 0.0;
      if (!out_fx.empty()) out_fx[i] = 0.0;
    }
  }
}

double pair_elastic_energy(const ContactLaw& law, const PlanarState& p, PairListView list,
                           std::size_t only) {
  double e = 0.0;
  for (std::size_t k = 0; k < list.i.size(); ++k) {
    const std::uint32_t i = list.i[k], j = list.j[k];
    if (only < p.x.size() && i != only && j != only) continue;
    const double dx = p.x[i] - p.x[j], dz = p.z[i] - p.z[j];
    const double ri = p.radius[i], rj = p.radius[j];
    if (!in_contact(dx, dz, ri + rj)) continue;
    const double delta = ri + rj - std::sqrt(dx * dx + dz * dz);
    e += contact_elastic_energy(law, ri * rj / (ri + rj), delta,
                                list.sx[k] * list.sx[k] + list.sz[k] * list.sz[k]);
  }
  return e;
}

double wall_elastic_energy(const ContactLaw& law, const Wall& wall, const PlanarState& p,
                           std::span<const double> sx, std::span<const double> sz,
                           std::size_t only) {
  double e = 0.0;
  const bool one = only < p.x.size();
  for (std::size_t i = one ? only : 0; i < (one ? only + 1 : p.x.size()); ++i) {
    const double ri = p.radius[i];
    const WallContact wc = wall_contact(wall, Vec2{p.x[i], p.z[i]});
    if (!wall_touches(wall, wc, ri) || !(wc.r > 0.0)) continue;
    e += contact_elastic_energy(law, ri, ri - wc.r, sx[i] * sx[i] + sz[i] * sz[i]);
  }
  return e;
}

} // namespace silo
