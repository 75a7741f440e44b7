#pragma once
// The definition of PairKernel::operator(), included by the per-instruction-set files. One
// kernel for both models: S (spatial) adds the quasi-2D model's y components.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>

#include "contact_kernels.hpp"
#include "hertz_mindlin.hpp"
#include "pair_kernel_simd.hpp"
#include "simd.hpp"

namespace silo {

namespace {
// One field of the particles q[0], .. q[W - 1] as a batch (W scalar loads put together in
// registers; a hardware gather was 11 % slower on the whole step, and going through an
// aligned buffer 4 % slower, on the AMD EPYC of docs/speed.md).
template <class B, std::size_t... L>
inline B lanes(const double* f, const std::uint32_t* q, std::index_sequence<L...>) {
  if constexpr (sizeof...(L) == 8) {
#if defined(__AVX512F__)
    return _mm512_set_pd(f[q[7]], f[q[6]], f[q[5]], f[q[4]], f[q[3]], f[q[2]], f[q[1]], f[q[0]]);
#endif
  } else if constexpr (sizeof...(L) == 4) {
#if defined(__AVX__)
    return _mm256_set_pd(f[q[3]], f[q[2]], f[q[1]], f[q[0]]);
#endif
  } else {
    return _mm_set_pd(f[q[1]], f[q[0]]);
  }
}

// The lanes' deepest overlaps (a batch maximum) joined to the statistics' maximum, as
// merge() joins two maxima.
template <class B> inline void join_deepest(ContactStats& stats, const B& deepest) {
  alignas(64) double lane[B::size];
  deepest.store_aligned(lane);
  for (std::size_t l = 0; l < B::size; ++l)
    if (!(lane[l] <= stats.max_overlap_ratio)) stats.max_overlap_ratio = lane[l];
}

// Owners: the forces go to the owned particles only (a separate instance, so that the one
// thread's pass keeps its plain additions).
template <class Arch, bool S, bool Owners>
ContactStats pair_batches(const ContactLaw& law, const PairBatchArgs& a) {
  using B = Batch<Arch>;
  using V = std::conditional_t<S, VecB3<Arch>, VecB<Arch>>;
  using Spin = std::conditional_t<S, VecB3<Arch>, B>;
  constexpr std::size_t W = B::size;
  constexpr std::size_t Y = S ? W : 1; // the y lanes' storage (unused when planar)
  ContactStats stats;
  alignas(64) double ofx[W], ofz[W], oti[W], otj[W];
  alignas(64) double ofy[Y], otxi[Y], otzi[Y], otxj[Y], otzj[Y];
  alignas(64) bool in[W];
  B deepest(0.0);
  const bool forget = !law.keep_shear_until_rebuild;
  auto clear = [&](std::size_t k) {
    a.sx[k] = 0.0, a.sz[k] = 0.0;
    if constexpr (S) a.sy[k] = 0.0;
  };
  for (std::size_t k0 = a.begin; k0 < a.begin + a.pairs; k0 += W) {
    const std::uint32_t* pi = a.i + k0;
    const std::uint32_t* pj = a.j + k0;
    auto gi = [&](const double* f) { return lanes<B>(f, pi, std::make_index_sequence<W>{}); };
    auto gj = [&](const double* f) { return lanes<B>(f, pj, std::make_index_sequence<W>{}); };
    const B bri = gi(a.radius), brj = gj(a.radius);
    V d;
    d.x = gi(a.x) - gj(a.x);
    d.z = gi(a.z) - gj(a.z);
    if constexpr (S) d.y = gi(a.y) - gj(a.y);
    const B radsum = bri + brj;
    const B d2 = dot(d, d);
    const auto touching = d2 < radsum * radsum; // in_contact(), lane by lane
    touching.store_aligned(in);
    if (!xsimd::any(touching)) { // the shear forgotten or kept; nothing to add
      if (forget)
        for (std::size_t l = 0; l < W; ++l) clear(k0 + l);
      continue;
    }
    const B bmi = gi(a.mass), bmj = gj(a.mass);
    const B r = xsimd::sqrt(d2);
    const B rinv = B(1.0) / r;
    const B delta = radsum - r;
    const B r_star = bri * brj / (bri + brj);
    const B m_star = bmi * bmj / (bmi + bmj);
    const B ci = bri - 0.5 * delta, cj = brj - 0.5 * delta;
    V v_rel, shear;
    v_rel.x = gi(a.vx) - gj(a.vx);
    v_rel.z = gi(a.vz) - gj(a.vz);
    shear.x = B::load_unaligned(a.sx + k0), shear.z = B::load_unaligned(a.sz + k0);
    Spin w_lever;
    if constexpr (S) {
      v_rel.y = gi(a.vy) - gj(a.vy);
      shear.y = B::load_unaligned(a.sy + k0);
      const VecB3<Arch> wvi{gi(a.wx), gi(a.w), gi(a.wz)};
      const VecB3<Arch> wvj{gj(a.wx), gj(a.w), gj(a.wz)};
      w_lever = ci * wvi + cj * wvj;
    } else {
      w_lever = ci * gi(a.w) + cj * gj(a.w);
    }
    V shear_old;
    if (forget) {
      shear_old.x = shear_old.z = B(0.0);
      if constexpr (S) shear_old.y = B(0.0);
    } else {
      shear_old = shear;
    }
    const auto c = hertz_mindlin<V, Spin, B>(law, r_star, m_star, d, rinv, delta, v_rel, w_lever,
                                             shear, a.update_shear, a.dt);
    // Lanes apart: zero results, and their shear forgotten or kept.
    const B zero(0.0);
    auto keep = [&](const B& v) { return xsimd::select(touching, v, zero); };
    const V shear_out = where(touching, shear, shear_old);
    shear_out.x.store_unaligned(a.sx + k0);
    shear_out.z.store_unaligned(a.sz + k0);
    keep(c.force.x).store_aligned(ofx);
    keep(c.force.z).store_aligned(ofz);
    if constexpr (S) {
      shear_out.y.store_unaligned(a.sy + k0);
      keep(c.force.y).store_aligned(ofy);
      const VecB3<Arch> ti = neg(ci) * c.n_cross_ft, tj = neg(cj) * c.n_cross_ft;
      keep(ti.x).store_aligned(otxi), keep(ti.y).store_aligned(oti), keep(ti.z).store_aligned(otzi);
      keep(tj.x).store_aligned(otxj), keep(tj.y).store_aligned(otj), keep(tj.z).store_aligned(otzj);
    } else {
      keep(neg(ci) * c.n_cross_ft).store_aligned(oti);
      keep(neg(cj) * c.n_cross_ft).store_aligned(otj);
    }
    // The statistics without a branch: the count, and the deepest overlap as a maximum over
    // the lanes (every ratio of a lane in contact is finite and positive, as the positions
    // are finite, so the maximum is the scalar code's whatever the order).
    deepest = xsimd::max(deepest, keep(delta / xsimd::min(bri, brj)));
    for (std::size_t l = 0; l < W; ++l) stats.contacts += in[l];
    // pair_forces()' additions, lane by lane in list order (a lane apart adds zeros, which
    // leave a sum that started at +0 unchanged: contact_kernels.hpp).
    auto add_i = [&](std::size_t l) {
      const std::uint32_t i = pi[l];
      a.fx[i] += ofx[l], a.fz[i] += ofz[l];
      if constexpr (S) a.fy[i] += ofy[l], a.tx[i] += otxi[l], a.tz[i] += otzi[l];
      a.t[i] += oti[l];
    };
    auto add_j = [&](std::size_t l) {
      const std::uint32_t j = pj[l];
      a.fx[j] += -ofx[l], a.fz[j] += -ofz[l];
      if constexpr (S) a.fy[j] += -ofy[l], a.tx[j] += otxj[l], a.tz[j] += otzj[l];
      a.t[j] += otj[l];
    };
    if (!Owners || (a.mixed && !a.mixed[(k0 - a.begin) / W])) {
      for (std::size_t l = 0; l < W; ++l) add_i(l), add_j(l);
    } else { // owned particles only; a pair whose i another owner has counts there
      for (std::size_t l = 0; l < W; ++l) {
        const bool owns_i = pi[l] - a.own_begin < a.own_span;
        if (owns_i) add_i(l);
        if (pj[l] - a.own_begin < a.own_span) add_j(l);
        stats.contacts -= in[l] && !owns_i;
      }
    }
  }
  join_deepest(stats, deepest);
  return stats;
}
} // namespace

template <class Arch> StateScan IntegrateKernel::operator()(Arch, const IntegrateArgs& a) const {
  using B = Batch<Arch>;
  using M = Mask<Arch>;
  constexpr std::size_t W = B::size;
  const double dtf = 0.5 * a.dt;
  const double dtf_rotate = dtf / 0.4; // as kick(): 1 / (2/5), sphere inertia
  const B bdtf(dtf), brot(dtf_rotate), bgx(a.gx), bgz(a.gz), bdt(a.dt);
  const B largest(std::numeric_limits<double>::max()), limit(a.limit);
  const bool spatial = a.y != nullptr;
  // scan_state(): |v| <= the largest double fails exactly for infinities and NaN; d^2 <= limit
  // fails for a particle too far and for NaN.
  M finite(true), stay(true);
  auto check = [&](const B& v) { finite = finite && (xsimd::abs(v) <= largest); };
  for (std::size_t i = 0; i < a.count; i += W) {
    const B m = B::load_unaligned(a.mass + i), r = B::load_unaligned(a.radius + i);
    const B fx = B::load_unaligned(a.fx + i) + m * bgx;
    const B fz = B::load_unaligned(a.fz + i) + m * bgz;
    const B dtfm = bdtf / m;
    const B dti_rotate = brot / (r * r * m);
    const B t = B::load_unaligned(a.t + i);
    B vx = B::load_unaligned(a.vx + i), vz = B::load_unaligned(a.vz + i);
    B w = B::load_unaligned(a.w + i);
    // Each kick as kick() makes it: the same additions, one after the other.
    for (unsigned k = 0; k < a.kicks; ++k)
      vx = vx + dtfm * fx, vz = vz + dtfm * fz, w = w + dti_rotate * t;
    vx.store_unaligned(a.vx + i), vz.store_unaligned(a.vz + i);
    w.store_unaligned(a.w + i);
    B vy, wx, wz;
    if (spatial) {
      const B fy = B::load_unaligned(a.fy + i), tx = B::load_unaligned(a.tx + i),
              tz = B::load_unaligned(a.tz + i);
      vy = B::load_unaligned(a.vy + i), wx = B::load_unaligned(a.wx + i);
      wz = B::load_unaligned(a.wz + i);
      for (unsigned k = 0; k < a.kicks; ++k)
        vy = vy + dtfm * fy, wx = wx + dti_rotate * tx, wz = wz + dti_rotate * tz;
      vy.store_unaligned(a.vy + i), wx.store_unaligned(a.wx + i), wz.store_unaligned(a.wz + i);
    }
    if (!a.drift) continue;
    const B x = B::load_unaligned(a.x + i) + bdt * vx;
    const B z = B::load_unaligned(a.z + i) + bdt * vz;
    x.store_unaligned(a.x + i), z.store_unaligned(a.z + i);
    check(x), check(z), check(vx), check(vz), check(w);
    B y;
    if (spatial) {
      y = B::load_unaligned(a.y + i) + bdt * vy;
      y.store_unaligned(a.y + i);
      check(y), check(vy), check(wx), check(wz);
    }
    if (a.x_ref) {
      const B dx = x - B::load_unaligned(a.x_ref + i), dz = z - B::load_unaligned(a.z_ref + i);
      B d2 = dx * dx + dz * dz;
      if (spatial) {
        const B dy = y - B::load_unaligned(a.y_ref + i);
        d2 = d2 + dy * dy;
      }
      stay = stay && (d2 <= limit);
    }
  }
  return {!xsimd::all(finite), !xsimd::all(stay)};
}

namespace {
// wall_forces()' contact law for a face (Wall::Kind::face) on a batch: the centres at signed
// distance dist along the normal (0, ny, 0), with their radii, masses, velocities and spins;
// updates shear. Returns the law's result, the torque and the overlap.
template <class Arch> struct FaceContact {
  ContactResult<VecB3<Arch>, VecB3<Arch>, Batch<Arch>> c;
  VecB3<Arch> torque;
  Batch<Arch> delta;
};
template <class Arch>
inline FaceContact<Arch>
face_law(const ContactLaw& law, const Batch<Arch>& br, const Batch<Arch>& m,
         const Batch<Arch>& dist, const Batch<Arch>& ny, const VecB3<Arch>& v,
         const VecB3<Arch>& spin, VecB3<Arch>& shear, bool update_shear, double dt) {
  using B = Batch<Arch>;
  const VecB3<Arch> d{B(0.0), dist * ny, B(0.0)};
  const B rinv = B(1.0) / dist;
  const B delta = br - dist;
  const B ci = br - 0.5 * delta;
  const auto c = hertz_mindlin<VecB3<Arch>, VecB3<Arch>, B>(law, br, m, d, rinv, delta, v,
                                                            ci * spin, shear, update_shear, dt);
  return {c, neg(ci) * c.n_cross_ft, delta};
}
} // namespace

template <class Arch>
ContactStats FaceKernel::operator()(Arch, const ContactLaw& law, const FaceBatchArgs& a) const {
  using B = Batch<Arch>;
  using V = VecB3<Arch>;
  constexpr std::size_t W = B::size;
  ContactStats stats;
  alignas(64) double osx[W], osy[W], osz[W], ofx[W], ofy[W], ofz[W], otx[W], oty[W], otz[W];
  alignas(64) double oratio[W], odist[W];
  alignas(64) bool in[W];
  const B face_y(a.face_y), face_ny(a.face_ny);
  for (std::size_t k0 = 0; k0 < a.count; k0 += W) {
    const std::uint32_t* q = a.near + k0;
    auto get = [&](const double* f) { return lanes<B>(f, q, std::make_index_sequence<W>{}); };
    const B br = get(a.radius);
    // wall_contact() of a face: the signed distance along its normal; touching iff below R.
    const B dist = (get(a.y) - face_y) * face_ny;
    const auto touching = dist < br;
    touching.store_aligned(in);
    auto apart = [&](std::size_t l) {
      const std::uint32_t i = q[l];
      a.sx[i] = 0.0, a.sy[i] = 0.0, a.sz[i] = 0.0;
      if (a.out_fx) a.out_fx[i] = 0.0;
      if (a.out_fz) a.out_fz[i] = 0.0;
    };
    if (!xsimd::any(touching)) {
      for (std::size_t l = 0; l < W; ++l) apart(l);
      continue;
    }
    V shear{get(a.sx), get(a.sy), get(a.sz)};
    const auto [c, torque, delta] =
        face_law<Arch>(law, br, get(a.mass), dist, face_ny, V{get(a.vx), get(a.vy), get(a.vz)},
                       V{get(a.wx), get(a.w), get(a.wz)}, shear, a.update_shear, a.dt);
    const B ratio = delta / br;
    c.force.x.store_aligned(ofx), c.force.y.store_aligned(ofy), c.force.z.store_aligned(ofz);
    torque.x.store_aligned(otx), torque.y.store_aligned(oty), torque.z.store_aligned(otz);
    shear.x.store_aligned(osx), shear.y.store_aligned(osy), shear.z.store_aligned(osz);
    ratio.store_aligned(oratio);
    dist.store_aligned(odist);
    for (std::size_t l = 0; l < W; ++l) {
      const std::uint32_t i = q[l];
      if (!in[l]) {
        apart(l);
        continue;
      }
      ++stats.contacts;
      if (!(odist[l] > 0.0)) { // the centre reached or crossed the wall: a failure, no force
        stats.max_overlap_ratio = std::numeric_limits<double>::infinity();
        continue;
      }
      a.sx[i] = osx[l], a.sy[i] = osy[l], a.sz[i] = osz[l];
      a.fx[i] += ofx[l], a.fz[i] += ofz[l], a.fy[i] += ofy[l];
      a.tx[i] += otx[l], a.t[i] += oty[l], a.tz[i] += otz[l];
      if (a.out_fx) a.out_fx[i] = ofx[l];
      if (a.out_fz) a.out_fz[i] = ofz[l];
      if (!(oratio[l] <= stats.max_overlap_ratio)) stats.max_overlap_ratio = oratio[l];
    }
  }
  return stats;
}

template <class Arch>
ContactStats FacesKernel::operator()(Arch, const ContactLaw& law, const FacesBatchArgs& a) const {
  using B = Batch<Arch>;
  using V = VecB3<Arch>;
  constexpr std::size_t W = B::size;
  ContactStats stats;
  alignas(64) bool in[W];
  const B zero(0.0), y0(a.face_y[0]), y1(a.face_y[1]), ny0(a.face_ny[0]), ny1(a.face_ny[1]);
  B deepest(0.0);
  for (std::size_t i = 0; i < a.count; i += W) {
    auto get = [&](const double* f) { return B::load_unaligned(f + i); };
    auto put = [&](double* f, const B& x) { x.store_unaligned(f + i); };
    const B br = get(a.radius), y = get(a.y);
    // wall_contact() of each face: the signed distance along its normal; touching iff below R.
    const B d0 = (y - y0) * ny0, d1 = (y - y1) * ny1;
    const auto t0 = d0 < br, t1 = d1 < br, t = t0 || t1;
    if (!xsimd::any(t)) {
      for (int f = 0; f < 2; ++f) {
        put(a.sx[f], zero), put(a.sy[f], zero), put(a.sz[f], zero);
        if (a.out_fx[f]) put(a.out_fx[f], zero);
      }
      continue;
    }
    const B dist = xsimd::select(t0, d0, d1);
    if (xsimd::any(t0 && t1) || xsimd::any(t && !(dist > zero))) {
      // Both faces touched, or a centre on or behind a face: the face kernel, face by face.
      alignas(64) std::uint32_t near[W];
      for (std::size_t l = 0; l < W; ++l) near[l] = std::uint32_t(i + l);
      for (int f = 0; f < 2; ++f) {
        const FaceBatchArgs one{
            nullptr, a.y,         nullptr,  a.vx,        a.vy,         a.vz, a.wx,
            a.w,     a.wz,        a.radius, a.mass,      near,         W,    a.sx[f],
            a.sy[f], a.sz[f],     a.fx,     a.fy,        a.fz,         a.tx, a.t,
            a.tz,    a.out_fx[f], nullptr,  a.face_y[f], a.face_ny[f], a.dt, a.update_shear};
        merge(stats, FaceKernel{}(Arch{}, law, one));
      }
      continue;
    }
    // One face per lane (the one touched; the other face's values where neither is, unused).
    auto pick = [&](double* const* f) { return xsimd::select(t0, get(f[0]), get(f[1])); };
    V shear{pick(a.sx), pick(a.sy), pick(a.sz)};
    const auto [c, torque, delta] = face_law<Arch>(
        law, br, get(a.mass), dist, xsimd::select(t0, ny0, ny1), V{get(a.vx), get(a.vy), get(a.vz)},
        V{get(a.wx), get(a.w), get(a.wz)}, shear, a.update_shear, a.dt);
    // A lane apart from a face gets zero shear from it; a lane adds +0 where it touches
    // neither, which leaves its sums unchanged (contact_kernels.hpp).
    const std::array<Mask<Arch>, 2> touches{t0, t1};
    for (int f = 0; f < 2; ++f) {
      auto keep = [&](const B& x) { return xsimd::select(touches[f], x, zero); };
      put(a.sx[f], keep(shear.x)), put(a.sy[f], keep(shear.y)), put(a.sz[f], keep(shear.z));
      if (a.out_fx[f]) put(a.out_fx[f], keep(c.force.x));
    }
    auto add = [&](double* f, const B& x) { put(f, get(f) + xsimd::select(t, x, zero)); };
    add(a.fx, c.force.x), add(a.fz, c.force.z), add(a.fy, c.force.y);
    add(a.tx, torque.x), add(a.t, torque.y), add(a.tz, torque.z);
    t.store_aligned(in);
    for (std::size_t l = 0; l < W; ++l) stats.contacts += in[l];
    deepest = xsimd::max(deepest, xsimd::select(t, delta / br, zero)); // finite, positive
  }
  join_deepest(stats, deepest);
  return stats;
}

template <class Arch>
ContactStats PairKernel::operator()(Arch, const ContactLaw& law, const PairBatchArgs& a) const {
  const bool owners = a.own_begin != 0 || a.own_span != UINT32_MAX;
  if (a.y)
    return owners ? pair_batches<Arch, true, true>(law, a)
                  : pair_batches<Arch, true, false>(law, a);
  return owners ? pair_batches<Arch, false, true>(law, a)
                : pair_batches<Arch, false, false>(law, a);
}

} // namespace silo
