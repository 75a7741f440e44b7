// The SIMD candidate search (CellGrid's) and the owned pairs' positions (OwnedKernel) for avx512f,
// compiled with its flags (in a file of its own, as the wall kernels:
// kernels/simd_walls_avx512f.cpp).
#include "pair_kernel_simd_impl.hpp"

namespace silo {
template std::size_t CandidateKernel::operator()<xsimd::avx512f>(xsimd::avx512f,
                                                                 const CandidateArgs&) const;
template std::size_t OwnedKernel::operator()<xsimd::avx512f>(xsimd::avx512f,
                                                             const OwnedArgs&) const;
} // namespace silo
