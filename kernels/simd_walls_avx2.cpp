// The SIMD wall kernels (one wall of any kind, both faces in one pass) for avx2, compiled with
// its flags. (Files of their own: beside the pair kernel they change what the compiler inlines
// there; a field's gather had become a call, 5-10 % of a quasi-2D step.)
#include "pair_kernel_simd_impl.hpp"

namespace silo {
template ContactStats WallKernel::operator()<xsimd::avx2>(xsimd::avx2, const ContactLaw&,
                                                          const WallBatchArgs&) const;
template ContactStats FacesKernel::operator()<xsimd::avx2>(xsimd::avx2, const ContactLaw&,
                                                           const FacesBatchArgs&) const;
template std::size_t NearKernel::operator()<xsimd::avx2>(xsimd::avx2, const NearBatchArgs&) const;
} // namespace silo
