// PairKernel for avx512f, compiled with that instruction set's flags (kernels/CMakeLists.txt).
#include "pair_kernel_simd_impl.hpp"

namespace silo {
template ContactStats FaceKernel::operator()<xsimd::avx512f>(xsimd::avx512f, const ContactLaw&,
                                                             const FaceBatchArgs&) const;
template ContactStats PairKernel::operator()<xsimd::avx512f>(xsimd::avx512f, const ContactLaw&,
                                                             const PairBatchArgs&) const;
} // namespace silo
