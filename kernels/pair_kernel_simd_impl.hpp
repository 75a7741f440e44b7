#pragma once
// The definition of PairKernel::operator(), included by the per-instruction-set files. One
// kernel for both models: S (spatial) adds the quasi-2D model's y components.
#include <cmath>
#include <cstdint>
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

template <class Arch>
ContactStats PairKernel::operator()(Arch, const ContactLaw& law, const PairBatchArgs& a) const {
  return a.y ? pair_batches<Arch, true>(law, a) : pair_batches<Arch, false>(law, a);
}

} // namespace silo
