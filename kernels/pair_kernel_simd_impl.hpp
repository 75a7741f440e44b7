#pragma once
// The definition of PairKernel::operator(), included by the per-instruction-set files.
#include <cmath>
#include <cstdint>

#include "contact_kernels.hpp"
#include "hertz_mindlin.hpp"
#include "pair_kernel_simd.hpp"
#include "simd.hpp"

namespace silo {

template <class Arch>
ContactStats PairKernel::operator()(Arch, const ContactLaw& law, const PairBatchArgs& a) const {
  using B = Batch<Arch>;
  constexpr std::size_t W = B::size;
  ContactStats stats;
  alignas(64) double xi[W], zi[W], vxi[W], vzi[W], wi[W], ri[W], mi[W];
  alignas(64) double xj[W], zj[W], vxj[W], vzj[W], wj[W], rj[W], mj[W];
  alignas(64) double sx[W], sz[W];
  alignas(64) double osx[W], osz[W], ofx[W], ofz[W], oti[W], otj[W], oratio[W];
  alignas(64) bool in[W];
  const bool forget = !law.keep_shear_until_rebuild;
  for (std::size_t k0 = a.begin; k0 < a.begin + a.pairs; k0 += W) {
    for (std::size_t l = 0; l < W; ++l) {
      const std::uint32_t i = a.i[k0 + l], j = a.j[k0 + l];
      xi[l] = a.x[i], zi[l] = a.z[i], vxi[l] = a.vx[i], vzi[l] = a.vz[i], wi[l] = a.w[i];
      ri[l] = a.radius[i], mi[l] = a.mass[i];
      xj[l] = a.x[j], zj[l] = a.z[j], vxj[l] = a.vx[j], vzj[l] = a.vz[j], wj[l] = a.w[j];
      rj[l] = a.radius[j], mj[l] = a.mass[j];
      sx[l] = a.sx[k0 + l], sz[l] = a.sz[k0 + l];
    }
    const B bri = B::load_aligned(ri), brj = B::load_aligned(rj);
    const B bmi = B::load_aligned(mi), bmj = B::load_aligned(mj);
    const VecB<Arch> d{B::load_aligned(xi) - B::load_aligned(xj),
                       B::load_aligned(zi) - B::load_aligned(zj)};
    const B radsum = bri + brj;
    const B d2 = d.x * d.x + d.z * d.z;
    const auto touching = d2 < radsum * radsum; // in_contact(), lane by lane
    touching.store_aligned(in);
    if (!xsimd::any(touching)) {
      for (std::size_t l = 0; l < W; ++l) {
        a.slots[a.slot_of[2 * (k0 + l)]].touching = 0;
        a.slots[a.slot_of[2 * (k0 + l) + 1]].touching = 0;
        if (forget) a.sx[k0 + l] = 0.0, a.sz[k0 + l] = 0.0;
      }
      continue;
    }
    const B r = xsimd::sqrt(d2);
    const B rinv = B(1.0) / r;
    const B delta = radsum - r;
    const B r_star = bri * brj / (bri + brj);
    const B m_star = bmi * bmj / (bmi + bmj);
    const B ci = bri - 0.5 * delta, cj = brj - 0.5 * delta;
    const VecB<Arch> v_rel{B::load_aligned(vxi) - B::load_aligned(vxj),
                           B::load_aligned(vzi) - B::load_aligned(vzj)};
    const B w_lever = ci * B::load_aligned(wi) + cj * B::load_aligned(wj);
    VecB<Arch> shear{B::load_aligned(sx), B::load_aligned(sz)};
    const auto c = hertz_mindlin<VecB<Arch>, B, B>(law, r_star, m_star, d, rinv, delta, v_rel,
                                                   w_lever, shear, a.update_shear, a.dt);
    c.force.x.store_aligned(ofx);
    c.force.z.store_aligned(ofz);
    (neg(ci) * c.n_cross_ft).store_aligned(oti);
    (neg(cj) * c.n_cross_ft).store_aligned(otj);
    shear.x.store_aligned(osx);
    shear.z.store_aligned(osz);
    (delta / xsimd::min(bri, brj)).store_aligned(oratio);
    for (std::size_t l = 0; l < W; ++l) {
      const std::size_t k = k0 + l;
      PairSlot& si = a.slots[a.slot_of[2 * k]];
      PairSlot& sj = a.slots[a.slot_of[2 * k + 1]];
      if (!in[l]) {
        si.touching = sj.touching = 0;
        if (forget) a.sx[k] = 0.0, a.sz[k] = 0.0;
        continue;
      }
      a.sx[k] = osx[l], a.sz[k] = osz[l];
      si = {ofx[l], ofz[l], oti[l], 1};
      sj = {-ofx[l], -ofz[l], otj[l], 1};
      ++stats.contacts;
      if (!(oratio[l] <= stats.max_overlap_ratio)) stats.max_overlap_ratio = oratio[l];
    }
  }
  return stats;
}

} // namespace silo
