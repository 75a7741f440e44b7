// The SIMD kernels (pairs, faces, integration) for avx2, compiled with its flags.
#include "pair_kernel_simd_impl.hpp"

namespace silo {
template StateScan IntegrateKernel::operator()<xsimd::avx2>(xsimd::avx2,
                                                            const IntegrateArgs&) const;
template ContactStats FaceKernel::operator()<xsimd::avx2>(xsimd::avx2, const ContactLaw&,
                                                          const FaceBatchArgs&) const;
template ContactStats PairKernel::operator()<xsimd::avx2>(xsimd::avx2, const ContactLaw&,
                                                          const PairBatchArgs&) const;
template ContactStats FacesKernel::operator()<xsimd::avx2>(xsimd::avx2, const ContactLaw&,
                                                           const FacesBatchArgs&) const;
} // namespace silo
