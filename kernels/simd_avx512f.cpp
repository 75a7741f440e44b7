// The SIMD kernels (pairs, integration) for avx512f, compiled with its flags.
#include "pair_kernel_simd_impl.hpp"

namespace silo {
template StateScan IntegrateKernel::operator()<xsimd::avx512f>(xsimd::avx512f,
                                                               const IntegrateArgs&) const;
template ContactStats PairKernel::operator()<xsimd::avx512f>(xsimd::avx512f, const ContactLaw&,
                                                             const PairBatchArgs&) const;
} // namespace silo
