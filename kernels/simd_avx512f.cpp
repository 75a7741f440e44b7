// The SIMD kernels (pairs, faces, integration) for avx512f, compiled with its flags.
#include "pair_kernel_simd_impl.hpp"

namespace silo {
template StateScan IntegrateKernel::operator()<xsimd::avx512f>(xsimd::avx512f,
                                                               const IntegrateArgs&) const;
template ContactStats FaceKernel::operator()<xsimd::avx512f>(xsimd::avx512f, const ContactLaw&,
                                                             const FaceBatchArgs&) const;
template ContactStats PairKernel::operator()<xsimd::avx512f>(xsimd::avx512f, const ContactLaw&,
                                                             const PairBatchArgs&) const;
template ContactStats FacesKernel::operator()<xsimd::avx512f>(xsimd::avx512f, const ContactLaw&,
                                                              const FacesBatchArgs&) const;
} // namespace silo
