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

ContactStats pair_forces_simd(const ContactLaw& law, const PlanarState& p, PairListView list,
                              const PlanarForces& f, double dt, bool update_shear) {
  static auto kernel = xsimd::dispatch<Archs>(PairKernel{});
  const std::size_t n = list.i.size(), full = n - n % simd_width();
  const PairBatchArgs args{p.x.data(),    p.z.data(),      p.vx.data(),    p.vz.data(),
                           p.w.data(),    p.radius.data(), p.mass.data(),  list.i.data(),
                           list.j.data(), list.sx.data(),  list.sz.data(), f.fx.data(),
                           f.fz.data(),   f.t.data(),      full,           dt,
                           update_shear};
  ContactStats stats = kernel(law, args);
  // The last pairs (fewer than a batch): the scalar kernel, continuing in list order.
  if (full < n) {
    const PairListView rest{list.i.subspan(full), list.j.subspan(full), list.sx.subspan(full),
                            list.sz.subspan(full)};
    merge(stats, pair_forces(law, p, rest, f, dt, update_shear));
  }
  return stats;
}

std::string simd_arch() {
  const auto a = xsimd::available_architectures();
  return a.avx512f ? "avx512f" : a.avx2 ? "avx2" : "sse2";
}

} // namespace silo
