// The SIMD kernels (pairs, integration) for avx2, compiled with its flags.
#include "pair_kernel_simd_impl.hpp"

namespace silo {
template StateScan IntegrateKernel::operator()<xsimd::avx2>(xsimd::avx2,
                                                            const IntegrateArgs&) const;
template ContactStats PairKernel::operator()<xsimd::avx2>(xsimd::avx2, const ContactLaw&,
                                                          const PairBatchArgs&) const;
} // namespace silo
