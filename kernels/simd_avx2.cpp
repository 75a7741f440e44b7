// PairKernel for avx2, compiled with that instruction set's flags (kernels/CMakeLists.txt).
#include "pair_kernel_simd_impl.hpp"

namespace silo {
template ContactStats FaceKernel::operator()<xsimd::avx2>(xsimd::avx2, const ContactLaw&,
                                                          const FaceBatchArgs&) const;
template ContactStats PairKernel::operator()<xsimd::avx2>(xsimd::avx2, const ContactLaw&,
                                                          const PairBatchArgs&) const;
} // namespace silo
