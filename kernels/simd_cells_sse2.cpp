// The SIMD candidate search (CellGrid's) and the owned pairs' positions (OwnedKernel) for sse2,
// compiled with its flags (in a file of its own, as the wall kernels: kernels/simd_walls_sse2.cpp).
#include "pair_kernel_simd_impl.hpp"

namespace silo {
template std::size_t CandidateKernel::operator()<xsimd::sse2>(xsimd::sse2,
                                                              const CandidateArgs&) const;
template std::size_t OwnedKernel::operator()<xsimd::sse2>(xsimd::sse2, const OwnedArgs&) const;
} // namespace silo
