#pragma once
// The definition of PairKernel::operator(), included by the per-instruction-set files. One
// kernel for both models: S (spatial) adds the quasi-2D model's y components.
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "contact_kernels.hpp"
#include "hertz_mindlin.hpp"
#include "pair_kernel_simd.hpp"
#include "simd.hpp"

namespace silo {

namespace {
template <class Arch, bool S>
ContactStats pair_batches(const ContactLaw& law, const PairBatchArgs& a) {
  using B = Batch<Arch>;
  using V = std::conditional_t<S, VecB3<Arch>, VecB<Arch>>;
  using Spin = std::conditional_t<S, VecB3<Arch>, B>;
  constexpr std::size_t W = B::size;
  constexpr std::size_t Y = S ? W : 1; // the y lanes' storage (unused when planar)
  ContactStats stats;
  alignas(64) double xi[W], zi[W], vxi[W], vzi[W], wi[W], ri[W], mi[W];
  alignas(64) double xj[W], zj[W], vxj[W], vzj[W], wj[W], rj[W], mj[W];
  alignas(64) double yi[Y], vyi[Y], wxi[Y], wzi[Y], yj[Y], vyj[Y], wxj[Y], wzj[Y];
  alignas(64) double sx[W], sz[W], sy[Y];
  alignas(64) double osx[W], osz[W], ofx[W], ofz[W], oti[W], otj[W], oratio[W];
  alignas(64) double osy[Y], ofy[Y], otxi[Y], otzi[Y], otxj[Y], otzj[Y];
  alignas(64) bool in[W];
  const bool forget = !law.keep_shear_until_rebuild;
  auto clear = [&](std::size_t k) {
    a.sx[k] = 0.0, a.sz[k] = 0.0;
    if constexpr (S) a.sy[k] = 0.0;
  };
  auto apart = [&](std::size_t k) {
    if constexpr (S) {
      a.slots3[a.slot_of[2 * k]].touching = 0;
      a.slots3[a.slot_of[2 * k + 1]].touching = 0;
    } else {
      a.slots[a.slot_of[2 * k]].touching = 0;
      a.slots[a.slot_of[2 * k + 1]].touching = 0;
    }
    if (forget) clear(k);
  };
  for (std::size_t k0 = a.begin; k0 < a.begin + a.pairs; k0 += W) {
    for (std::size_t l = 0; l < W; ++l) {
      const std::uint32_t i = a.i[k0 + l], j = a.j[k0 + l];
      xi[l] = a.x[i], zi[l] = a.z[i], vxi[l] = a.vx[i], vzi[l] = a.vz[i], wi[l] = a.w[i];
      ri[l] = a.radius[i], mi[l] = a.mass[i];
      xj[l] = a.x[j], zj[l] = a.z[j], vxj[l] = a.vx[j], vzj[l] = a.vz[j], wj[l] = a.w[j];
      rj[l] = a.radius[j], mj[l] = a.mass[j];
      sx[l] = a.sx[k0 + l], sz[l] = a.sz[k0 + l];
      if constexpr (S) {
        yi[l] = a.y[i], vyi[l] = a.vy[i], wxi[l] = a.wx[i], wzi[l] = a.wz[i];
        yj[l] = a.y[j], vyj[l] = a.vy[j], wxj[l] = a.wx[j], wzj[l] = a.wz[j];
        sy[l] = a.sy[k0 + l];
      }
    }
    const B bri = B::load_aligned(ri), brj = B::load_aligned(rj);
    const B bmi = B::load_aligned(mi), bmj = B::load_aligned(mj);
    V d;
    d.x = B::load_aligned(xi) - B::load_aligned(xj);
    d.z = B::load_aligned(zi) - B::load_aligned(zj);
    if constexpr (S) d.y = B::load_aligned(yi) - B::load_aligned(yj);
    const B radsum = bri + brj;
    const B d2 = dot(d, d);
    const auto touching = d2 < radsum * radsum; // in_contact(), lane by lane
    touching.store_aligned(in);
    if (!xsimd::any(touching)) {
      for (std::size_t l = 0; l < W; ++l) apart(k0 + l);
      continue;
    }
    const B r = xsimd::sqrt(d2);
    const B rinv = B(1.0) / r;
    const B delta = radsum - r;
    const B r_star = bri * brj / (bri + brj);
    const B m_star = bmi * bmj / (bmi + bmj);
    const B ci = bri - 0.5 * delta, cj = brj - 0.5 * delta;
    V v_rel, shear;
    v_rel.x = B::load_aligned(vxi) - B::load_aligned(vxj);
    v_rel.z = B::load_aligned(vzi) - B::load_aligned(vzj);
    shear.x = B::load_aligned(sx), shear.z = B::load_aligned(sz);
    Spin w_lever;
    if constexpr (S) {
      v_rel.y = B::load_aligned(vyi) - B::load_aligned(vyj);
      shear.y = B::load_aligned(sy);
      const VecB3<Arch> wvi{B::load_aligned(wxi), B::load_aligned(wi), B::load_aligned(wzi)};
      const VecB3<Arch> wvj{B::load_aligned(wxj), B::load_aligned(wj), B::load_aligned(wzj)};
      w_lever = ci * wvi + cj * wvj;
    } else {
      w_lever = ci * B::load_aligned(wi) + cj * B::load_aligned(wj);
    }
    const auto c = hertz_mindlin<V, Spin, B>(law, r_star, m_star, d, rinv, delta, v_rel, w_lever,
                                             shear, a.update_shear, a.dt);
    c.force.x.store_aligned(ofx);
    c.force.z.store_aligned(ofz);
    shear.x.store_aligned(osx);
    shear.z.store_aligned(osz);
    if constexpr (S) {
      c.force.y.store_aligned(ofy);
      shear.y.store_aligned(osy);
      const VecB3<Arch> ti = neg(ci) * c.n_cross_ft, tj = neg(cj) * c.n_cross_ft;
      ti.x.store_aligned(otxi), ti.y.store_aligned(oti), ti.z.store_aligned(otzi);
      tj.x.store_aligned(otxj), tj.y.store_aligned(otj), tj.z.store_aligned(otzj);
    } else {
      (neg(ci) * c.n_cross_ft).store_aligned(oti);
      (neg(cj) * c.n_cross_ft).store_aligned(otj);
    }
    (delta / xsimd::min(bri, brj)).store_aligned(oratio);
    for (std::size_t l = 0; l < W; ++l) {
      const std::size_t k = k0 + l;
      if (!in[l]) {
        apart(k);
        continue;
      }
      a.sx[k] = osx[l], a.sz[k] = osz[l];
      if constexpr (S) {
        a.sy[k] = osy[l];
        a.slots3[a.slot_of[2 * k]] = {ofx[l], ofy[l], ofz[l], otxi[l], oti[l], otzi[l], 1};
        a.slots3[a.slot_of[2 * k + 1]] = {-ofx[l], -ofy[l], -ofz[l], otxj[l], otj[l], otzj[l], 1};
      } else {
        a.slots[a.slot_of[2 * k]] = {ofx[l], ofz[l], oti[l], 1};
        a.slots[a.slot_of[2 * k + 1]] = {-ofx[l], -ofz[l], otj[l], 1};
      }
      ++stats.contacts;
      if (!(oratio[l] <= stats.max_overlap_ratio)) stats.max_overlap_ratio = oratio[l];
    }
  }
  return stats;
}
} // namespace

template <class Arch> void IntegrateKernel::operator()(Arch, const IntegrateArgs& a) const {
  using B = Batch<Arch>;
  constexpr std::size_t W = B::size;
  const double dtf = 0.5 * a.dt;
  const double dtf_rotate = dtf / 0.4; // as kick(): 1 / (2/5), sphere inertia
  const B bdtf(dtf), brot(dtf_rotate), bgx(a.gx), bgz(a.gz), bdt(a.dt);
  const bool spatial = a.y != nullptr;
  for (std::size_t i = 0; i < a.count; i += W) {
    const B m = B::load_unaligned(a.mass + i), r = B::load_unaligned(a.radius + i);
    const B fx = B::load_unaligned(a.fx + i) + m * bgx;
    const B fz = B::load_unaligned(a.fz + i) + m * bgz;
    const B dtfm = bdtf / m;
    (B::load_unaligned(a.vx + i) + dtfm * fx).store_unaligned(a.vx + i);
    (B::load_unaligned(a.vz + i) + dtfm * fz).store_unaligned(a.vz + i);
    const B dti_rotate = brot / (r * r * m);
    (B::load_unaligned(a.w + i) + dti_rotate * B::load_unaligned(a.t + i)).store_unaligned(a.w + i);
    if (spatial) {
      (B::load_unaligned(a.vy + i) + dtfm * B::load_unaligned(a.fy + i)).store_unaligned(a.vy + i);
      (B::load_unaligned(a.wx + i) + dti_rotate * B::load_unaligned(a.tx + i))
          .store_unaligned(a.wx + i);
      (B::load_unaligned(a.wz + i) + dti_rotate * B::load_unaligned(a.tz + i))
          .store_unaligned(a.wz + i);
    }
    if (a.drift) {
      (B::load_unaligned(a.x + i) + bdt * B::load_unaligned(a.vx + i)).store_unaligned(a.x + i);
      (B::load_unaligned(a.z + i) + bdt * B::load_unaligned(a.vz + i)).store_unaligned(a.z + i);
      if (spatial)
        (B::load_unaligned(a.y + i) + bdt * B::load_unaligned(a.vy + i)).store_unaligned(a.y + i);
    }
  }
}

template <class Arch>
ContactStats FaceKernel::operator()(Arch, const ContactLaw& law, const FaceBatchArgs& a) const {
  using B = Batch<Arch>;
  using V = VecB3<Arch>;
  constexpr std::size_t W = B::size;
  ContactStats stats;
  alignas(64) double y[W], vx[W], vy[W], vz[W], wx[W], wy[W], wz[W], r[W], m[W];
  alignas(64) double sx[W], sy[W], sz[W];
  alignas(64) double osx[W], osy[W], osz[W], ofx[W], ofy[W], ofz[W], otx[W], oty[W], otz[W];
  alignas(64) double oratio[W], odist[W];
  alignas(64) bool in[W];
  const B face_y(a.face_y), face_ny(a.face_ny);
  for (std::size_t k0 = 0; k0 < a.count; k0 += W) {
    for (std::size_t l = 0; l < W; ++l) {
      const std::uint32_t i = a.near[k0 + l];
      y[l] = a.y[i], r[l] = a.radius[i];
    }
    const B br = B::load_aligned(r);
    // wall_contact() of a face: the signed distance along its normal; touching iff below R.
    const B dist = (B::load_aligned(y) - face_y) * face_ny;
    const auto touching = dist < br;
    touching.store_aligned(in);
    dist.store_aligned(odist);
    if (!xsimd::any(touching)) {
      for (std::size_t l = 0; l < W; ++l) {
        const std::uint32_t i = a.near[k0 + l];
        a.sx[i] = 0.0, a.sy[i] = 0.0, a.sz[i] = 0.0;
        if (a.out_fx) a.out_fx[i] = 0.0;
        if (a.out_fz) a.out_fz[i] = 0.0;
      }
      continue;
    }
    for (std::size_t l = 0; l < W; ++l) {
      const std::uint32_t i = a.near[k0 + l];
      vx[l] = a.vx[i], vy[l] = a.vy[i], vz[l] = a.vz[i];
      wx[l] = a.wx[i], wy[l] = a.w[i], wz[l] = a.wz[i], m[l] = a.mass[i];
      sx[l] = a.sx[i], sy[l] = a.sy[i], sz[l] = a.sz[i];
    }
    const V d{B(0.0), dist * face_ny, B(0.0)};
    const B rinv = B(1.0) / dist;
    const B delta = br - dist;
    const B ci = br - 0.5 * delta;
    const V v{B::load_aligned(vx), B::load_aligned(vy), B::load_aligned(vz)};
    const V spin{B::load_aligned(wx), B::load_aligned(wy), B::load_aligned(wz)};
    V shear{B::load_aligned(sx), B::load_aligned(sy), B::load_aligned(sz)};
    const auto c = hertz_mindlin<V, V, B>(law, br, B::load_aligned(m), d, rinv, delta, v, ci * spin,
                                          shear, a.update_shear, a.dt);
    c.force.x.store_aligned(ofx), c.force.y.store_aligned(ofy), c.force.z.store_aligned(ofz);
    const V torque = neg(ci) * c.n_cross_ft;
    torque.x.store_aligned(otx), torque.y.store_aligned(oty), torque.z.store_aligned(otz);
    shear.x.store_aligned(osx), shear.y.store_aligned(osy), shear.z.store_aligned(osz);
    (delta / br).store_aligned(oratio);
    for (std::size_t l = 0; l < W; ++l) {
      const std::uint32_t i = a.near[k0 + l];
      if (!in[l]) {
        a.sx[i] = 0.0, a.sy[i] = 0.0, a.sz[i] = 0.0;
        if (a.out_fx) a.out_fx[i] = 0.0;
        if (a.out_fz) a.out_fz[i] = 0.0;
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
ContactStats PairKernel::operator()(Arch, const ContactLaw& law, const PairBatchArgs& a) const {
  return a.y ? pair_batches<Arch, true>(law, a) : pair_batches<Arch, false>(law, a);
}

} // namespace silo
