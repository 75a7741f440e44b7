#include "pair_kernel_simd.hpp"

namespace silo {

namespace {
using Archs = xsimd::arch_list<xsimd::avx512f, xsimd::avx2, xsimd::sse2>;

// The width of the instruction set the dispatcher picks.
struct Width {
  template <class Arch> std::size_t operator()(Arch) const {
    return Arch::alignment() / sizeof(double); // the register width (batch<> needs its flags)
  }
};
} // namespace

std::size_t simd_width() {
  static auto w = xsimd::dispatch<Archs>(Width{});
  return w();
}

ContactStats pair_results_simd(const ContactLaw& law, const ParticleState& p, PairListView list,
                               const PairResults& r, std::size_t begin, std::size_t end, double dt,
                               bool update_shear) {
  static auto kernel = xsimd::dispatch<Archs>(PairKernel{});
  const std::size_t full = (end - begin) - (end - begin) % simd_width();
  PairBatchArgs args{p.x.data(),       p.z.data(),      p.vx.data(),    p.vz.data(),
                     p.w.data(),       p.radius.data(), p.mass.data(),  list.i.data(),
                     list.j.data(),    list.sx.data(),  list.sz.data(), r.slots.data(),
                     r.slot_of.data(), begin,           full,           dt,
                     update_shear};
  if (p.spatial()) {
    args.y = p.y.data(), args.vy = p.vy.data(), args.wx = p.wx.data(), args.wz = p.wz.data();
    args.sy = list.sy.data(), args.slots3 = r.slots3.data();
  }
  ContactStats stats = full ? kernel(law, args) : ContactStats{};
  // The last pairs (fewer than a batch): the scalar code, continuing in list order.
  if (begin + full < end)
    merge(stats, pair_results(law, p, list, r, begin + full, end, dt, update_shear));
  return stats;
}

std::string simd_arch() {
  const auto a = xsimd::available_architectures();
  return a.avx512f ? "avx512f" : a.avx2 ? "avx2" : "sse2";
}

} // namespace silo
