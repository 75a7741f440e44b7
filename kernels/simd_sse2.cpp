// The SIMD kernels (pairs, integration) for sse2, compiled with its flags.
#include "pair_kernel_simd_impl.hpp"

namespace silo {
template StateScan IntegrateKernel::operator()<xsimd::sse2>(xsimd::sse2,
                                                            const IntegrateArgs&) const;
template ContactStats PairKernel::operator()<xsimd::sse2>(xsimd::sse2, const ContactLaw&,
                                                          const PairBatchArgs&) const;
} // namespace silo
