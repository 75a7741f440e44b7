#pragma once
// The definition of PairKernel::operator(), included by the per-instruction-set files. One
// kernel for both models: S (spatial) adds the quasi-2D model's y components.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>

#include "contact_kernels.hpp"
#include "hertz_mindlin.hpp"
#include "pair_kernel_simd.hpp"
#include "simd.hpp"

namespace silo {

namespace {
// One field of the particles q[0], .. q[W - 1] as a batch (W scalar loads put together in
// registers; a hardware gather was 11 % slower on the whole step, and going through an
// aligned buffer 4 % slower, on the AMD EPYC of docs/speed.md).
template <class B, std::size_t... L>
[[gnu::always_inline]] inline B lanes(const double* f, const std::uint32_t* q,
                                      std::index_sequence<L...>) {
  if constexpr (sizeof...(L) == 8) {
#if defined(__AVX512F__)
    return _mm512_set_pd(f[q[7]], f[q[6]], f[q[5]], f[q[4]], f[q[3]], f[q[2]], f[q[1]], f[q[0]]);
#endif
  } else if constexpr (sizeof...(L) == 4) {
#if defined(__AVX__)
    return _mm256_set_pd(f[q[3]], f[q[2]], f[q[1]], f[q[0]]);
#endif
  } else {
    return _mm_set_pd(f[q[1]], f[q[0]]);
  }
}

// Whether a particle of pi[0 .. W] or pj[0 .. W] lies outside [begin, begin + span): one
// unsigned comparison per lane, in vector registers on AVX-512 and AVX2.
template <std::size_t W>
inline bool foreign(const std::uint32_t* pi, const std::uint32_t* pj, std::uint32_t begin,
                    std::uint32_t span) {
#if defined(__AVX512F__)
  if constexpr (W == 8) {
    const __m512i b = _mm512_set1_epi32(int(begin)), s = _mm512_set1_epi32(int(span));
    // pi in the low 8 lanes, pj in the high (the maskz form with every lane kept: the plain
    // one's undefined source trips GCC 12's -Wuninitialized where this is inlined into a lambda)
    const __m512i v = _mm512_maskz_inserti64x4(
        0xff, _mm512_castsi256_si512(_mm256_loadu_si256((const __m256i*)pi)),
        _mm256_loadu_si256((const __m256i*)pj), 1);
    return _mm512_cmpge_epu32_mask(_mm512_sub_epi32(v, b), s) != 0;
  }
#endif
#if defined(__AVX2__)
  if constexpr (W == 4) {
    // Unsigned x >= s as signed (x ^ 2^31) > (s - 1) ^ 2^31, for s > 0 (an empty range owns
    // nothing: every lane foreign).
    if (span == 0) return true;
    const __m256i flip = _mm256_set1_epi32(INT32_MIN), b = _mm256_set1_epi32(int(begin));
    const __m256i lim = _mm256_xor_si256(_mm256_set1_epi32(int(span - 1)), flip);
    const __m256i v =
        _mm256_inserti128_si256(_mm256_castsi128_si256(_mm_loadu_si128((const __m128i*)pi)),
                                _mm_loadu_si128((const __m128i*)pj), 1);
    const __m256i x = _mm256_xor_si256(_mm256_sub_epi32(v, b), flip);
    return _mm256_movemask_epi8(_mm256_cmpgt_epi32(x, lim)) != 0;
  }
#endif
  bool out = false;
  for (std::size_t l = 0; l < W; ++l) out |= (pi[l] - begin >= span) | (pj[l] - begin >= span);
  return out;
}

#if defined(__AVX512F__)
// The shuffles of the transposes below, as the maskz forms with every lane kept (the plain
// intrinsics' undefined source trips GCC 12's -Wuninitialized); the same instructions.
[[gnu::always_inline]] inline __m512d
lo2(__m512d a, __m512d b) { // within each 128-bit pair: a's even, b's even
  return _mm512_maskz_unpacklo_pd(0xff, a, b);
}
[[gnu::always_inline]] inline __m512d hi2(__m512d a, __m512d b) { // a's odd, b's odd
  return _mm512_maskz_unpackhi_pd(0xff, a, b);
}
template <int Imm>
[[gnu::always_inline]] inline __m512d pick4(__m512d a, __m512d b) { // 128-bit pairs: a a b b
  return _mm512_maskz_shuffle_f64x2(0xff, a, b, Imm);
}
// Six batches of 8 lanes (r[0] .. r[5]) as 8 rows of (r0 r1 r2 r3 r4 r5 0 0), row l lane l's.
[[gnu::always_inline]] inline void to_rows(const __m512d* r, __m512d* row) {
  const __m512d z = _mm512_setzero_pd();
  const __m512d t0 = lo2(r[0], r[1]), t1 = hi2(r[0], r[1]);
  const __m512d t2 = lo2(r[2], r[3]), t3 = hi2(r[2], r[3]);
  const __m512d t4 = lo2(r[4], r[5]), t5 = hi2(r[4], r[5]);
  constexpr int lo = _MM_SHUFFLE(2, 0, 2, 0), hi = _MM_SHUFFLE(3, 1, 3, 1);
  auto four = [&](__m512d a, __m512d b, __m512d c, int k) { // rows k, k + 4, k + 2, k + 6
    const __m512d v = pick4<lo>(a, b), vv = pick4<hi>(a, b);
    const __m512d w = pick4<lo>(c, z), ww = pick4<hi>(c, z);
    row[k] = pick4<lo>(v, w), row[k + 4] = pick4<hi>(v, w);
    row[k + 2] = pick4<lo>(vv, ww), row[k + 6] = pick4<hi>(vv, ww);
  };
  four(t0, t2, t4, 0);
  four(t1, t3, t5, 1);
}
// The 8 x 8 transpose: column c of the rows as out[c].
[[gnu::always_inline]] inline void transpose8(const __m512d* row, __m512d* out) {
  const __m512d t0 = lo2(row[0], row[1]), t1 = hi2(row[0], row[1]);
  const __m512d t2 = lo2(row[2], row[3]), t3 = hi2(row[2], row[3]);
  const __m512d t4 = lo2(row[4], row[5]), t5 = hi2(row[4], row[5]);
  const __m512d t6 = lo2(row[6], row[7]), t7 = hi2(row[6], row[7]);
  constexpr int lo = _MM_SHUFFLE(2, 0, 2, 0), hi = _MM_SHUFFLE(3, 1, 3, 1);
  auto four = [&](__m512d a, __m512d b, __m512d c, __m512d d, int k) {
    const __m512d v = pick4<lo>(a, b), vv = pick4<hi>(a, b);
    const __m512d w = pick4<lo>(c, d), ww = pick4<hi>(c, d);
    out[k] = pick4<lo>(v, w), out[k + 4] = pick4<hi>(v, w);
    out[k + 2] = pick4<lo>(vv, ww), out[k + 6] = pick4<hi>(vv, ww);
  };
  four(t0, t2, t4, t6, 0);
  four(t1, t3, t5, t7, 1);
}

// Three batches of 8 lanes' planar sums (fx, fz, t) as 8 rows of (fx fz t 0), row l lane l's:
// rows 0 and 2 in the low and high half of out[0], 4 and 6 in out[1], 1 and 3 in out[2], 5 and
// 7 in out[3].
[[gnu::always_inline]] inline void to_rows4(__m512d fx, __m512d fz, __m512d t, __m512d* out) {
  const __m512d z = _mm512_setzero_pd();
  const __m512d t0 = lo2(fx, fz), t1 = hi2(fx, fz), t2 = lo2(t, z), t3 = hi2(t, z);
  const __m512i first = _mm512_set_epi64(11, 10, 3, 2, 9, 8, 1, 0); // pairs 0 and 1 of each
  const __m512i second = _mm512_set_epi64(15, 14, 7, 6, 13, 12, 5, 4);
  out[0] = _mm512_permutex2var_pd(t0, first, t2), out[1] = _mm512_permutex2var_pd(t0, second, t2);
  out[2] = _mm512_permutex2var_pd(t1, first, t3), out[3] = _mm512_permutex2var_pd(t1, second, t3);
}
[[gnu::always_inline]] inline __m256d low4(__m512d v) {
  return _mm512_castpd512_pd256(v);
}
[[gnu::always_inline]] inline __m256d high4(__m512d v) {
  return _mm512_maskz_extractf64x4_pd(0xf, v, 1);
}

// PairBatchArgs::rows of the particles rows_begin .. rows_end written into fx .. tz (S: the
// quasi-2D model's rows of eight, else the planar rows of four), and zeroed.
template <bool S> inline void rows_to_forces(const PairBatchArgs& a) {
  constexpr std::size_t R = ForceRows::width(S);
  std::size_t p = a.rows_begin;
  const __m512d zero = _mm512_setzero_pd();
  for (; p + 8 <= a.rows_end; p += 8) {
    if constexpr (S) {
      __m512d row[8], col[8];
      for (std::size_t l = 0; l < 8; ++l) {
        row[l] = _mm512_load_pd(a.rows + R * (p + l));
        _mm512_store_pd(a.rows + R * (p + l), zero);
      }
      transpose8(row, col);
      _mm512_storeu_pd(a.fx + p, col[0]), _mm512_storeu_pd(a.fz + p, col[1]);
      _mm512_storeu_pd(a.t + p, col[2]), _mm512_storeu_pd(a.fy + p, col[3]);
      _mm512_storeu_pd(a.tx + p, col[4]), _mm512_storeu_pd(a.tz + p, col[5]);
    } else {
      __m512d two[4]; // rows 2k and 2k + 1: fx fz t 0 fx fz t 0
      for (std::size_t k = 0; k < 4; ++k) {
        two[k] = _mm512_loadu_pd(a.rows + R * (p + 2 * k)); // (an odd p: on a 32-byte edge)
        _mm512_storeu_pd(a.rows + R * (p + 2 * k), zero);
      }
      // fx of four rows, then their fz; and their t (and four zeros)
      const __m512i xz = _mm512_set_epi64(13, 9, 5, 1, 12, 8, 4, 0);
      const __m512i tt = _mm512_set_epi64(15, 11, 7, 3, 14, 10, 6, 2);
      const __m512d a0 = _mm512_permutex2var_pd(two[0], xz, two[1]);
      const __m512d a1 = _mm512_permutex2var_pd(two[2], xz, two[3]);
      const __m512d c0 = _mm512_permutex2var_pd(two[0], tt, two[1]);
      const __m512d c1 = _mm512_permutex2var_pd(two[2], tt, two[3]);
      constexpr int lo = _MM_SHUFFLE(1, 0, 1, 0), hi = _MM_SHUFFLE(3, 2, 3, 2);
      _mm512_storeu_pd(a.fx + p, pick4<lo>(a0, a1)), _mm512_storeu_pd(a.fz + p, pick4<hi>(a0, a1));
      _mm512_storeu_pd(a.t + p, pick4<lo>(c0, c1));
    }
  }
  for (; p < a.rows_end; ++p) {
    double* row = a.rows + R * p;
    a.fx[p] = row[0], a.fz[p] = row[1], a.t[p] = row[2];
    if constexpr (S) a.fy[p] = row[3], a.tx[p] = row[4], a.tz[p] = row[5];
    std::fill(row, row + R, 0.0);
  }
}
#endif

// The lanes' deepest overlaps (a batch maximum) joined to the statistics' maximum, as
// merge() joins two maxima.
template <class B> inline void join_deepest(ContactStats& stats, const B& deepest) {
  alignas(64) double lane[B::size];
  deepest.store_aligned(lane);
  for (std::size_t l = 0; l < B::size; ++l)
    if (!(lane[l] <= stats.max_overlap_ratio)) stats.max_overlap_ratio = lane[l];
}

// For four lanes (AVX2): per mask of lanes, the 32-bit lanes that bring the selected lanes to
// the front in order, as doubles (two each) and as 32-bit values.
struct Compress4 {
  alignas(32) std::int32_t d[16][8];
  alignas(32) std::int32_t u[16][8];
};
constexpr Compress4 make_compress4() {
  Compress4 c{};
  for (int bits = 0; bits < 16; ++bits) {
    int n = 0;
    for (int l = 0; l < 4; ++l)
      if (bits >> l & 1)
        c.d[bits][2 * n] = 2 * l, c.d[bits][2 * n + 1] = 2 * l + 1, c.u[bits][n++] = l;
  }
  return c;
}
constexpr Compress4 compress4 = make_compress4();

// The lanes of v that bits selects, appended at dst (which has room for a whole batch beyond
// them): a compress in registers on AVX-512, a permutation table on AVX2, lane by lane on SSE2.
template <class B> inline void append(double* dst, const B& v, unsigned bits, const bool* in) {
#if defined(__AVX512F__)
  if constexpr (B::size == 8) {
    _mm512_storeu_pd(dst, _mm512_maskz_compress_pd(__mmask8(bits), v));
    return;
  }
#endif
#if defined(__AVX2__)
  if constexpr (B::size == 4) {
    const __m256i perm = _mm256_load_si256((const __m256i*)compress4.d[bits]);
    _mm256_storeu_pd(dst, _mm256_castsi256_pd(
                              _mm256_permutevar8x32_epi32(_mm256_castpd_si256(__m256d(v)), perm)));
    return;
  }
#endif
  (void)bits;
  alignas(64) double lane[B::size];
  v.store_aligned(lane);
  std::size_t n = 0;
  for (std::size_t l = 0; l < B::size; ++l) dst[n] = lane[l], n += in[l];
}
// The lanes' bits of a mask (lane l: bit l).
template <class M> inline unsigned lane_bits(const M& m, const bool* in) {
#if defined(__AVX512F__)
  if constexpr (M::size == 8) return unsigned(m.data);
#endif
#if defined(__AVX2__)
  if constexpr (M::size == 4) return unsigned(_mm256_movemask_pd(__m256d(m)));
#endif
  (void)m;
  unsigned bits = 0;
  for (std::size_t l = 0; l < M::size; ++l) bits |= unsigned(in[l]) << l;
  return bits;
}
// 32-bit lanes (the low W of v) that bits selects, stored at dst: a compress on AVX-512, a
// permutation table on AVX2.
#if defined(__AVX512F__)
inline void store_selected(std::uint32_t* dst, __m512i v, unsigned bits) {
  _mm256_storeu_si256((__m256i*)dst,
                      _mm512_castsi512_si256(_mm512_maskz_compress_epi32(__mmask16(bits), v)));
}
#endif
#if defined(__AVX2__)
inline void store_selected(std::uint32_t* dst, __m256i v, unsigned bits) {
  const __m256i perm = _mm256_load_si256((const __m256i*)compress4.u[bits]);
  _mm_storeu_si128((__m128i*)dst, _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(v, perm)));
}
#endif
// The indices src[0 .. W] that bits selects, appended at dst (lane by lane without AVX2).
template <std::size_t W>
inline void append(std::uint32_t* dst, const std::uint32_t* src, unsigned bits, const bool* in) {
#if defined(__AVX512F__)
  if constexpr (W == 8)
    return store_selected(dst, _mm512_castsi256_si512(_mm256_loadu_si256((const __m256i*)src)),
                          bits);
#endif
#if defined(__AVX2__)
  if constexpr (W == 4)
    return store_selected(dst, _mm256_castsi128_si256(_mm_loadu_si128((const __m128i*)src)), bits);
#endif
  (void)bits;
  std::size_t n = 0;
  for (std::size_t l = 0; l < W; ++l) dst[n] = src[l], n += in[l];
}
// The indices first .. first + W that bits selects, appended at dst.
template <std::size_t W>
inline void append_range(std::uint32_t* dst, std::uint32_t first, unsigned bits, const bool* in) {
#if defined(__AVX512F__)
  if constexpr (W == 8)
    return store_selected(
        dst,
        _mm512_add_epi32(_mm512_set1_epi32(int(first)),
                         _mm512_set_epi32(0, 0, 0, 0, 0, 0, 0, 0, 7, 6, 5, 4, 3, 2, 1, 0)),
        bits);
#endif
#if defined(__AVX2__)
  if constexpr (W == 4)
    return store_selected(
        dst,
        _mm256_add_epi32(_mm256_set1_epi32(int(first)), _mm256_set_epi32(0, 0, 0, 0, 3, 2, 1, 0)),
        bits);
#endif
  alignas(32) std::uint32_t index[W];
  for (std::size_t l = 0; l < W; ++l) index[l] = first + std::uint32_t(l);
  append<W>(dst, index, bits, in);
}

// The keys pair_key(idi, ids[l]) of the lanes l that bits selects, appended at dst (which has
// room for a whole batch beyond them): the lower id in the high half.
template <std::size_t W>
inline void append_keys(std::uint64_t* dst, std::uint32_t idi, const std::uint32_t* ids,
                        unsigned bits) {
#if defined(__AVX512F__)
  if constexpr (W == 8) {
    const __m256i a = _mm256_set1_epi32(int(idi)), b = _mm256_loadu_si256((const __m256i*)ids);
    const __m512i lo = _mm512_cvtepu32_epi64(_mm256_min_epu32(a, b));
    const __m512i hi = _mm512_cvtepu32_epi64(_mm256_max_epu32(a, b));
    _mm512_storeu_si512(dst, _mm512_maskz_compress_epi64(
                                 __mmask8(bits), _mm512_or_si512(_mm512_slli_epi64(lo, 32), hi)));
    return;
  }
#endif
#if defined(__AVX2__)
  if constexpr (W == 4) {
    const __m128i a = _mm_set1_epi32(int(idi)), b = _mm_loadu_si128((const __m128i*)ids);
    const __m256i lo = _mm256_cvtepu32_epi64(_mm_min_epu32(a, b));
    const __m256i hi = _mm256_cvtepu32_epi64(_mm_max_epu32(a, b));
    const __m256i perm = _mm256_load_si256((const __m256i*)compress4.d[bits]);
    _mm256_storeu_si256((__m256i*)dst, _mm256_permutevar8x32_epi32(
                                           _mm256_or_si256(_mm256_slli_epi64(lo, 32), hi), perm));
    return;
  }
#endif
  std::size_t n = 0;
  for (std::size_t l = 0; l < W; ++l) {
    const std::uint32_t j = ids[l];
    dst[n] = idi < j ? (std::uint64_t(idi) << 32) | j : (std::uint64_t(j) << 32) | idi;
    n += bits >> l & 1u;
  }
}

// The candidates in contact, gathered in list order: the pair's index in the list, its
// particles, the centres' difference, the radii and the shear (the y fields when spatial).
template <std::size_t N> struct Touching {
  alignas(64) std::uint32_t k[N], i[N], j[N];
  alignas(64) double dx[N], dz[N], dy[N], ri[N], rj[N], sx[N], sz[N], sy[N];
  // Entry at copied to entry to (a batch's padding, or the last entries moved to the front).
  void copy(std::size_t to, std::size_t at, bool spatial) {
    k[to] = k[at], i[to] = i[at], j[to] = j[at];
    dx[to] = dx[at], dz[to] = dz[at], ri[to] = ri[at], rj[to] = rj[at];
    sx[to] = sx[at], sz[to] = sz[at];
    if (spatial) dy[to] = dy[at], sy[to] = sy[at];
  }
};

// in_contact() on a batch of candidate pairs pi, pj, lane by lane: their radii, the centres'
// difference and the lanes in contact.
template <class Arch, bool S> struct LaneTest {
  Batch<Arch> bri, brj;
  std::conditional_t<S, VecB3<Arch>, VecB<Arch>> d;
  Mask<Arch> touching;
};
template <class Arch, bool S>
[[gnu::always_inline]] inline LaneTest<Arch, S>
lane_test(const PairBatchArgs& a, const std::uint32_t* pi, const std::uint32_t* pj) {
  using B = Batch<Arch>;
  constexpr std::size_t W = B::size;
  auto gi = [&](const double* f) { return lanes<B>(f, pi, std::make_index_sequence<W>{}); };
  auto gj = [&](const double* f) { return lanes<B>(f, pj, std::make_index_sequence<W>{}); };
  const bool common = a.common_radius > 0.0;
  LaneTest<Arch, S> t{common ? B(a.common_radius) : gi(a.radius),
                      common ? B(a.common_radius) : gj(a.radius),
                      {},
                      {}};
  t.d.x = gi(a.x) - gj(a.x);
  t.d.z = gi(a.z) - gj(a.z);
  if constexpr (S) t.d.y = gi(a.y) - gj(a.y);
  const B radsum = t.bri + t.brj;
  t.touching = dot(t.d, t.d) < radsum * radsum;
  return t;
}

// The contact law on a batch of candidate pairs pi, pj (their radii, centres' difference d and
// shear given; the shear updated), with the contact radii and the overlap.
template <class Arch, bool S> struct LaneLaw {
  using B = Batch<Arch>;
  using V = std::conditional_t<S, VecB3<Arch>, VecB<Arch>>;
  using Spin = std::conditional_t<S, VecB3<Arch>, B>;
  ContactResult<V, Spin, B> c;
  B ci, cj, delta;
};
template <class Arch, bool S>
[[gnu::always_inline]] inline LaneLaw<Arch, S>
lane_law(const ContactLaw& law, const PairBatchArgs& a, const std::uint32_t* pi,
         const std::uint32_t* pj, const Batch<Arch>& bri, const Batch<Arch>& brj,
         const typename LaneLaw<Arch, S>::V& d, typename LaneLaw<Arch, S>::V& shear) {
  using B = Batch<Arch>;
  using V = typename LaneLaw<Arch, S>::V;
  using Spin = typename LaneLaw<Arch, S>::Spin;
  constexpr std::size_t W = B::size;
  auto gi = [&](const double* f) { return lanes<B>(f, pi, std::make_index_sequence<W>{}); };
  auto gj = [&](const double* f) { return lanes<B>(f, pj, std::make_index_sequence<W>{}); };
  const B radsum = bri + brj;
  const B r = xsimd::sqrt(dot(d, d));
  const B rinv = B(1.0) / r;
  const B delta = radsum - r;
  B r_star, m_star;
  if (a.common_radius > 0.0) { // every lane's radii and masses the same: their R* and m*
    r_star = B(a.common_r_star), m_star = B(a.common_m_star);
  } else {
    const B bmi = gi(a.mass), bmj = gj(a.mass);
    r_star = bri * brj / (bri + brj), m_star = bmi * bmj / (bmi + bmj);
  }
  const B ci = bri - 0.5 * delta, cj = brj - 0.5 * delta;
  V v_rel;
  v_rel.x = gi(a.vx) - gj(a.vx);
  v_rel.z = gi(a.vz) - gj(a.vz);
  Spin w_lever;
  if constexpr (S) {
    v_rel.y = gi(a.vy) - gj(a.vy);
    const VecB3<Arch> wvi{gi(a.wx), gi(a.w), gi(a.wz)};
    const VecB3<Arch> wvj{gj(a.wx), gj(a.w), gj(a.wz)};
    w_lever = ci * wvi + cj * wvj;
  } else {
    w_lever = ci * gi(a.w) + cj * gj(a.w);
  }
  return {hertz_mindlin<V, Spin, B>(law, r_star, m_star, d, rinv, delta, v_rel, w_lever, shear,
                                    a.update_shear, a.dt),
          ci, cj, delta};
}

// add_lanes()' maximum as the deepest overlap ratio (with a common radius it is the deepest
// overlap).
template <class B> inline B deepest_ratio(const PairBatchArgs& a, const B& deepest) {
  return a.common_radius > 0.0 ? deepest / B(a.common_radius) : deepest;
}

// A batch's results added to its particles, pair_forces()' additions lane by lane in list
// order, for the lanes 0 .. valid: with Masked all of them, of which those that touching (in)
// leaves out add zeros (which leave a sum that started at +0 unchanged: contact_kernels.hpp),
// else contacts only; the contacts and the deepest overlap counted. Owners: to the owned particles
// only, and a pair whose i another owner has counts there. To the arrays fx .. tz, or to the
// rows (PairBatchArgs::rows): the lanes' six sums turned into one row each, the same additions.
template <class Arch, bool S, bool Owners, bool Masked>
[[gnu::always_inline]] inline void
add_lanes(const PairBatchArgs& a, const std::uint32_t* pi, const std::uint32_t* pj,
          const LaneLaw<Arch, S>& r, const Batch<Arch>& bri, const Batch<Arch>& brj,
          const Mask<Arch>& touching, const bool* in, std::size_t valid, ContactStats& stats,
          Batch<Arch>& deepest) {
  using B = Batch<Arch>;
  constexpr std::size_t W = B::size;
  constexpr std::size_t Y = S ? W : 1; // the y lanes' storage (unused when planar)
  const B zero(0.0);
  auto keep = [&](const B& v) {
    if constexpr (Masked)
      return xsimd::select(touching, v, zero);
    else
      return v;
  };
  const auto& c = r.c;
  // The statistics without a branch: the count, and the deepest overlap as a maximum over the
  // lanes (every ratio of a contact is finite and positive, as the positions are finite, so the
  // maximum is the scalar code's whatever the order; lanes past valid repeat a contact's). With
  // a common radius, the deepest overlap itself, divided by the radius once at the end
  // (deepest_ratio(): a rounded division by a positive constant keeps the order, so the same
  // bits).
  deepest =
      xsimd::max(deepest, keep(a.common_radius > 0.0 ? r.delta : r.delta / xsimd::min(bri, brj)));
  if constexpr (Masked)
    stats.contacts += std::size_t(__builtin_popcount(lane_bits(touching, in)));
  else
    stats.contacts += valid;
  // The lanes' additions, to the owned particles: add_i(l) and add_j(l) for l = 0 .. valid.
  auto each_lane = [&](auto add_i, auto add_j) {
    bool mixed = false; // a particle of another owner in the batch
    if constexpr (Owners) mixed = foreign<W>(pi, pj, a.own_begin, a.own_span);
    if (!mixed) {
      for (std::size_t l = 0; l < valid; ++l) add_i(l), add_j(l);
      return;
    }
    for (std::size_t l = 0; l < valid; ++l) {
      const bool owns_i = pi[l] - a.own_begin < a.own_span;
      if (owns_i) add_i(l);
      if (pj[l] - a.own_begin < a.own_span) add_j(l);
      if constexpr (Masked)
        stats.contacts -= in[l] && !owns_i;
      else
        stats.contacts -= !owns_i;
    }
  };
#if defined(__AVX512F__)
  if constexpr (W == 8) {
    if (a.rows) {
      constexpr std::size_t R = ForceRows::width(S);
      auto add_row = [&](std::uint32_t q, auto v) {
        double* row = a.rows + R * q;
        if constexpr (S)
          _mm512_store_pd(row, _mm512_add_pd(_mm512_load_pd(row), v));
        else
          _mm256_store_pd(row, _mm256_add_pd(_mm256_load_pd(row), v));
      };
      if constexpr (S) {
        const VecB3<Arch> ti = neg(r.ci) * c.n_cross_ft, tj = neg(r.cj) * c.n_cross_ft;
        const B fx = keep(c.force.x), fz = keep(c.force.z), fy = keep(c.force.y);
        const __m512d on_i[6] = {fx, fz, keep(ti.y), fy, keep(ti.x), keep(ti.z)};
        const __m512d on_j[6] = {neg(fx), neg(fz), keep(tj.y), neg(fy), keep(tj.x), keep(tj.z)};
        __m512d row_i[W], row_j[W];
        to_rows(on_i, row_i), to_rows(on_j, row_j);
        each_lane([&](std::size_t l) { add_row(pi[l], row_i[l]); },
                  [&](std::size_t l) { add_row(pj[l], row_j[l]); });
      } else {
        const B fx = keep(c.force.x), fz = keep(c.force.z);
        __m512d two_i[4], two_j[4]; // lanes 0 2, 4 6, 1 3, 5 7 (to_rows4())
        to_rows4(fx, fz, keep(neg(r.ci) * c.n_cross_ft), two_i);
        to_rows4(neg(fx), neg(fz), keep(neg(r.cj) * c.n_cross_ft), two_j);
        auto row = [](const __m512d* two, std::size_t l) {
          const __m512d v = two[(l & 1) * 2 + (l >> 2)];
          return (l & 2) ? high4(v) : low4(v);
        };
        each_lane([&](std::size_t l) { add_row(pi[l], row(two_i, l)); },
                  [&](std::size_t l) { add_row(pj[l], row(two_j, l)); });
      }
      return;
    }
  }
#endif
  alignas(64) double ofx[W], ofz[W], oti[W], otj[W];
  alignas(64) double ofy[Y], otxi[Y], otzi[Y], otxj[Y], otzj[Y];
  keep(c.force.x).store_aligned(ofx);
  keep(c.force.z).store_aligned(ofz);
  if constexpr (S) {
    keep(c.force.y).store_aligned(ofy);
    const VecB3<Arch> ti = neg(r.ci) * c.n_cross_ft, tj = neg(r.cj) * c.n_cross_ft;
    keep(ti.x).store_aligned(otxi), keep(ti.y).store_aligned(oti), keep(ti.z).store_aligned(otzi);
    keep(tj.x).store_aligned(otxj), keep(tj.y).store_aligned(otj), keep(tj.z).store_aligned(otzj);
  } else {
    keep(neg(r.ci) * c.n_cross_ft).store_aligned(oti);
    keep(neg(r.cj) * c.n_cross_ft).store_aligned(otj);
  }
  each_lane(
      [&](std::size_t l) {
        const std::uint32_t i = pi[l];
        a.fx[i] += ofx[l], a.fz[i] += ofz[l];
        if constexpr (S) a.fy[i] += ofy[l], a.tx[i] += otxi[l], a.tz[i] += otzi[l];
        a.t[i] += oti[l];
      },
      [&](std::size_t l) {
        const std::uint32_t j = pj[l];
        a.fx[j] += -ofx[l], a.fz[j] += -ofz[l];
        if constexpr (S) a.fy[j] += -ofy[l], a.tx[j] += otxj[l], a.tz[j] += otzj[l];
        a.t[j] += otj[l];
      });
}

// The law on every lane of each batch with a contact, in place (PairBatchArgs::dense): the
// lanes apart add zeros. Owners: as compacted_batches().
template <class Arch, bool S, bool Owners>
[[gnu::flatten]] ContactStats in_place_batches(const ContactLaw& law, const PairBatchArgs& a) {
  using B = Batch<Arch>;
  using V = typename LaneLaw<Arch, S>::V;
  constexpr std::size_t W = B::size;
  ContactStats stats;
  alignas(64) bool in[W];
  B deepest(0.0);
  const bool forget = !law.keep_shear_until_rebuild;
  for (std::size_t k0 = a.begin; k0 < a.begin + a.pairs; k0 += W) {
    const std::uint32_t* pi = a.i + k0;
    const std::uint32_t* pj = a.j + k0;
    const auto [bri, brj, d, touching] = lane_test<Arch, S>(a, pi, pj);
    touching.store_aligned(in);
    if (!xsimd::any(touching)) { // the shear forgotten or kept; nothing to add
      if (forget)
        for (std::size_t l = 0; l < W; ++l) {
          a.sx[k0 + l] = 0.0, a.sz[k0 + l] = 0.0;
          if constexpr (S) a.sy[k0 + l] = 0.0;
        }
      continue;
    }
    V shear, shear_old;
    shear.x = B::load_unaligned(a.sx + k0), shear.z = B::load_unaligned(a.sz + k0);
    if constexpr (S) shear.y = B::load_unaligned(a.sy + k0);
    if (forget) {
      shear_old.x = shear_old.z = B(0.0);
      if constexpr (S) shear_old.y = B(0.0);
    } else {
      shear_old = shear;
    }
    const auto r = lane_law<Arch, S>(law, a, pi, pj, bri, brj, d, shear);
    // Lanes apart: zero results, and their shear forgotten or kept.
    const V shear_out = where(touching, shear, shear_old);
    shear_out.x.store_unaligned(a.sx + k0);
    shear_out.z.store_unaligned(a.sz + k0);
    if constexpr (S) shear_out.y.store_unaligned(a.sy + k0);
    add_lanes<Arch, S, Owners, true>(a, pi, pj, r, bri, brj, touching, in, W, stats, deepest);
  }
  join_deepest(stats, deepest_ratio(a, deepest));
  return stats;
}

// Owners: the forces go to the owned particles only (a separate instance, so that the one
// thread's pass keeps its plain additions).
//
// Two stages over chunks of the list: the contact test on every candidate, which appends the
// ones in contact to a buffer (and forgets the shear of the others, where the law forgets it);
// then the law on whole batches of that buffer. A candidate apart adds nothing (its lanes had
// added zeros, which leave the sums unchanged: contact_kernels.hpp), so the forces are the same
// additions in the same order, bit for bit, as in_place_batches() gives. The law runs on the
// contacts only (in the silo's discharge with a skin of 0.4 d, 58 % of the candidates), not on
// every lane of a batch that has one; the buffer's stores and loads cost more than that saves
// where nearly every candidate is a contact (dense_pairs()).
template <class Arch, bool S, bool Owners>
[[gnu::flatten]] ContactStats compacted_batches(const ContactLaw& law, const PairBatchArgs& a) {
  using B = Batch<Arch>;
  using V = typename LaneLaw<Arch, S>::V;
  constexpr std::size_t W = B::size;
  constexpr std::size_t Y = S ? W : 1;  // the y lanes' storage (unused when planar)
  constexpr std::size_t chunk = 16 * W; // candidates tested before the law runs
  ContactStats stats;
  alignas(64) double osx[W], osz[W], osy[Y];
  alignas(64) bool in[W];
  Touching<chunk + 2 * W> t;
  std::size_t n = 0; // entries of t waiting for the law
  B deepest(0.0);
  const bool forget = !law.keep_shear_until_rebuild;

  // The law on the entries h .. h + W of t, of which the first valid are contacts (the rest
  // repeat the last one, and are neither added nor written back).
  auto law_batch = [&](std::size_t h, std::size_t valid) {
    V d, shear;
    d.x = B::load_aligned(t.dx + h), d.z = B::load_aligned(t.dz + h);
    shear.x = B::load_aligned(t.sx + h), shear.z = B::load_aligned(t.sz + h);
    if constexpr (S) d.y = B::load_aligned(t.dy + h), shear.y = B::load_aligned(t.sy + h);
    const bool common = a.common_radius > 0.0;
    const B bri = common ? B(a.common_radius) : B::load_aligned(t.ri + h);
    const B brj = common ? B(a.common_radius) : B::load_aligned(t.rj + h);
    const auto r = lane_law<Arch, S>(law, a, t.i + h, t.j + h, bri, brj, d, shear);
    const std::uint32_t* pk = t.k + h;
    if (valid == W && pk[W - 1] - pk[0] == W - 1) { // consecutive pairs (a run in contact)
      shear.x.store_unaligned(a.sx + pk[0]), shear.z.store_unaligned(a.sz + pk[0]);
      if constexpr (S) shear.y.store_unaligned(a.sy + pk[0]);
    } else {
      shear.x.store_aligned(osx), shear.z.store_aligned(osz);
      if constexpr (S) shear.y.store_aligned(osy);
      for (std::size_t l = 0; l < valid; ++l) {
        const std::uint32_t k = pk[l];
        a.sx[k] = osx[l], a.sz[k] = osz[l];
        if constexpr (S) a.sy[k] = osy[l];
      }
    }
    add_lanes<Arch, S, Owners, false>(a, t.i + h, t.j + h, r, bri, brj, {}, nullptr, valid, stats,
                                      deepest);
  };

  const std::size_t end = a.begin + a.pairs;
  for (std::size_t c0 = a.begin; c0 < end; c0 += chunk) {
    // The contact test (in_contact(), lane by lane) on a chunk of candidates.
    for (std::size_t k0 = c0; k0 < std::min(end, c0 + chunk); k0 += W) {
      const std::uint32_t* pi = a.i + k0;
      const std::uint32_t* pj = a.j + k0;
      const auto [bri, brj, d, touching] = lane_test<Arch, S>(a, pi, pj);
      touching.store_aligned(in);
      const bool all = xsimd::all(touching);
      if (forget && !all) { // the shear of the candidates apart forgotten
        const B zero(0.0);
        xsimd::select(touching, B::load_unaligned(a.sx + k0), zero).store_unaligned(a.sx + k0);
        xsimd::select(touching, B::load_unaligned(a.sz + k0), zero).store_unaligned(a.sz + k0);
        if constexpr (S)
          xsimd::select(touching, B::load_unaligned(a.sy + k0), zero).store_unaligned(a.sy + k0);
      }
      if (!all && !xsimd::any(touching)) continue;
      const unsigned bits = lane_bits(touching, in);
      append_range<W>(t.k + n, std::uint32_t(k0), bits, in);
      append<W>(t.i + n, pi, bits, in);
      append<W>(t.j + n, pj, bits, in);
      append(t.dx + n, d.x, bits, in);
      append(t.dz + n, d.z, bits, in);
      if (a.common_radius == 0.0) append(t.ri + n, bri, bits, in), append(t.rj + n, brj, bits, in);
      append(t.sx + n, B::load_unaligned(a.sx + k0), bits, in);
      append(t.sz + n, B::load_unaligned(a.sz + k0), bits, in);
      if constexpr (S) {
        append(t.dy + n, d.y, bits, in);
        append(t.sy + n, B::load_unaligned(a.sy + k0), bits, in);
      }
      n += std::size_t(__builtin_popcount(bits));
    }
    // The law on the whole batches of contacts; the rest wait for the next chunk.
    const std::size_t full = n - n % W;
    for (std::size_t h = 0; h < full; h += W) law_batch(h, W);
    for (std::size_t e = full; e < n; ++e) t.copy(e - full, e, S);
    n -= full;
  }
  if (n > 0) { // the last contacts, padded with the last one
    for (std::size_t e = n; e < W; ++e) t.copy(e, n - 1, S);
    law_batch(0, n);
  }
  join_deepest(stats, deepest_ratio(a, deepest));
  return stats;
}

template <class Arch, bool S, bool Owners>
ContactStats pair_batches(const ContactLaw& law, const PairBatchArgs& a) {
  return a.dense ? in_place_batches<Arch, S, Owners>(law, a)
                 : compacted_batches<Arch, S, Owners>(law, a);
}
} // namespace

template <class Arch> StateScan IntegrateKernel::operator()(Arch, const IntegrateArgs& a) const {
  using B = Batch<Arch>;
  using M = Mask<Arch>;
  constexpr std::size_t W = B::size;
  const double dtf = 0.5 * a.dt;
  const double dtf_rotate = dtf / 0.4; // as kick(): 1 / (2/5), sphere inertia
  const B bdtf(dtf), brot(dtf_rotate), bgx(a.gx), bgz(a.gz), bdt(a.dt);
  const B largest(std::numeric_limits<double>::max()), limit(a.limit);
  const bool spatial = a.y != nullptr;
  // scan_state(): |v| <= the largest double fails exactly for infinities and NaN; d^2 <= limit
  // fails for a particle too far and for NaN.
  M finite(true), stay(true);
  auto check = [&](const B& v) { finite = finite && (xsimd::abs(v) <= largest); };
  // With a common radius and mass, the two divisions once (the same operations: the same bits).
  const bool common = a.common_radius > 0.0;
  const double cm = a.common_mass, cr = a.common_radius;
  const B common_dtfm(common ? dtf / cm : 0.0);
  const B common_rotate(common ? dtf_rotate / (cr * cr * cm) : 0.0);
  for (std::size_t i = 0; i < a.count; i += W) {
    const B m = common ? B(cm) : B::load_unaligned(a.mass + i);
    const B fx = B::load_unaligned(a.fx + i) + m * bgx;
    const B fz = B::load_unaligned(a.fz + i) + m * bgz;
    B dtfm, dti_rotate;
    if (common) {
      dtfm = common_dtfm, dti_rotate = common_rotate;
    } else {
      const B r = B::load_unaligned(a.radius + i);
      dtfm = bdtf / m, dti_rotate = brot / (r * r * m);
    }
    const B t = B::load_unaligned(a.t + i);
    B vx = B::load_unaligned(a.vx + i), vz = B::load_unaligned(a.vz + i);
    B w = B::load_unaligned(a.w + i);
    // Each kick as kick() makes it: the same additions, one after the other.
    for (unsigned k = 0; k < a.kicks; ++k)
      vx = vx + dtfm * fx, vz = vz + dtfm * fz, w = w + dti_rotate * t;
    vx.store_unaligned(a.vx + i), vz.store_unaligned(a.vz + i);
    w.store_unaligned(a.w + i);
    B vy, wx, wz;
    if (spatial) {
      const B fy = B::load_unaligned(a.fy + i), tx = B::load_unaligned(a.tx + i),
              tz = B::load_unaligned(a.tz + i);
      vy = B::load_unaligned(a.vy + i), wx = B::load_unaligned(a.wx + i);
      wz = B::load_unaligned(a.wz + i);
      for (unsigned k = 0; k < a.kicks; ++k)
        vy = vy + dtfm * fy, wx = wx + dti_rotate * tx, wz = wz + dti_rotate * tz;
      vy.store_unaligned(a.vy + i), wx.store_unaligned(a.wx + i), wz.store_unaligned(a.wz + i);
    }
    if (!a.drift) continue;
    const B x = B::load_unaligned(a.x + i) + bdt * vx;
    const B z = B::load_unaligned(a.z + i) + bdt * vz;
    x.store_unaligned(a.x + i), z.store_unaligned(a.z + i);
    check(x), check(z), check(vx), check(vz), check(w);
    B y;
    if (spatial) {
      y = B::load_unaligned(a.y + i) + bdt * vy;
      y.store_unaligned(a.y + i);
      check(y), check(vy), check(wx), check(wz);
    }
    if (a.x_ref) {
      const B dx = x - B::load_unaligned(a.x_ref + i), dz = z - B::load_unaligned(a.z_ref + i);
      B d2 = dx * dx + dz * dz;
      if (spatial) {
        const B dy = y - B::load_unaligned(a.y_ref + i);
        d2 = d2 + dy * dy;
      }
      stay = stay && (d2 <= limit);
    }
  }
  return {!xsimd::all(finite), !xsimd::all(stay)};
}

namespace {
// wall_forces()' contact law on a batch of wall contacts: the centres at d from their contact
// points, r = |d| (a plane's or a face's signed distance), with their radii, masses,
// velocities and spins; updates shear. The law's result, the torque and the overlap.
template <class Arch, class V, class Spin> struct WallLaw {
  ContactResult<V, Spin, Batch<Arch>> c;
  Spin torque;
  Batch<Arch> delta;
};
template <class Arch, class V, class Spin>
inline WallLaw<Arch, V, Spin> wall_law(const ContactLaw& law, const Batch<Arch>& br,
                                       const Batch<Arch>& m, const V& d, const Batch<Arch>& r,
                                       const V& v, const Spin& spin, V& shear, bool update_shear,
                                       double dt) {
  using B = Batch<Arch>;
  const B rinv = B(1.0) / r;
  const B delta = br - r;
  const B ci = br - 0.5 * delta;
  const auto c =
      hertz_mindlin<V, Spin, B>(law, br, m, d, rinv, delta, v, ci * spin, shear, update_shear, dt);
  return {c, neg(ci) * c.n_cross_ft, delta};
}

// WallKernel for one model (S: quasi-2D) and one kind of wall K.
template <class Arch, bool S, Wall::Kind K>
ContactStats wall_batches(const ContactLaw& law, const WallBatchArgs& a) {
  static_assert(S || K != Wall::Kind::face, "a face is a wall of the quasi-2D model");
  using B = Batch<Arch>;
  using V = std::conditional_t<S, VecB3<Arch>, VecB<Arch>>;
  using Spin = std::conditional_t<S, VecB3<Arch>, B>;
  constexpr std::size_t W = B::size;
  constexpr std::size_t Y = S ? W : 1; // the y lanes' storage (unused when planar)
  ContactStats stats;
  alignas(64) double osx[W], osz[W], ofx[W], ofz[W], ot[W], oratio[W], odist[W];
  alignas(64) double osy[Y], ofy[Y], otx[Y], otz[Y];
  alignas(64) bool in[W];
  const B zero(0.0), one(1.0);
  for (std::size_t k0 = 0; k0 < a.count; k0 += W) {
    const std::uint32_t* q = a.near + k0;
    auto get = [&](const double* f) { return lanes<B>(f, q, std::make_index_sequence<W>{}); };
    const B br = get(a.radius);
    // wall_contact() (wall_geometry.hpp) and wall_touches(): d from the contact point to the
    // centre (zero where not set), r its length (a plane's or a face's signed distance).
    V d;
    B r;
    Mask<Arch> touching;
    if constexpr (K == Wall::Kind::face) {
      r = (get(a.y) - B(a.face_y)) * B(a.face_ny);
      d.y = r * B(a.face_ny);
      touching = r < br;
    } else if constexpr (K == Wall::Kind::segment) {
      const B x = get(a.x), z = get(a.z), ax(a.ax), az(a.az), abx(a.abx), abz(a.abz);
      B s = ((x - ax) * abx + (z - az) * abz) / B(a.ab2);
      s = xsimd::select(s < zero, zero, xsimd::select(s > one, one, s));
      d.x = x - (ax + s * abx), d.z = z - (az + s * abz);
      const B d2 = d.x * d.x + d.z * d.z;
      r = xsimd::sqrt(d2);
      touching = d2 < br * br;
    } else {
      const B nx(a.nx), nz(a.nz);
      r = (get(a.x) - B(a.px)) * nx + (get(a.z) - B(a.pz)) * nz;
      d.x = r * nx, d.z = r * nz;
      touching = r < br;
    }
    touching.store_aligned(in);
    auto apart = [&](std::size_t l) {
      const std::uint32_t i = q[l];
      a.sx[i] = 0.0, a.sz[i] = 0.0;
      if constexpr (S) a.sy[i] = 0.0;
      if (a.out_fx) a.out_fx[i] = 0.0;
      if (a.out_fz) a.out_fz[i] = 0.0;
    };
    if (!xsimd::any(touching)) {
      for (std::size_t l = 0; l < W; ++l) apart(l);
      continue;
    }
    V shear, v;
    shear.x = get(a.sx), shear.z = get(a.sz);
    v.x = get(a.vx), v.z = get(a.vz);
    Spin spin;
    if constexpr (S) {
      shear.y = get(a.sy), v.y = get(a.vy);
      spin = VecB3<Arch>{get(a.wx), get(a.w), get(a.wz)};
    } else {
      spin = get(a.w);
    }
    const auto [c, torque, delta] =
        wall_law<Arch>(law, br, get(a.mass), d, r, v, spin, shear, a.update_shear, a.dt);
    c.force.x.store_aligned(ofx), c.force.z.store_aligned(ofz);
    shear.x.store_aligned(osx), shear.z.store_aligned(osz);
    if constexpr (S) {
      c.force.y.store_aligned(ofy), shear.y.store_aligned(osy);
      torque.x.store_aligned(otx), torque.y.store_aligned(ot), torque.z.store_aligned(otz);
    } else {
      torque.store_aligned(ot);
    }
    (delta / br).store_aligned(oratio);
    r.store_aligned(odist);
    for (std::size_t l = 0; l < W; ++l) {
      const std::uint32_t i = q[l];
      if (!in[l]) {
        apart(l);
        continue;
      }
      ++stats.contacts;
      if (!(odist[l] > 0.0)) { // the centre reached or crossed the wall: a failure, no force
        stats.max_overlap_ratio = std::numeric_limits<double>::infinity();
        continue;
      }
      a.sx[i] = osx[l], a.sz[i] = osz[l];
      a.fx[i] += ofx[l], a.fz[i] += ofz[l];
      if constexpr (S) a.sy[i] = osy[l], a.fy[i] += ofy[l], a.tx[i] += otx[l], a.tz[i] += otz[l];
      a.t[i] += ot[l];
      if (a.out_fx) a.out_fx[i] = ofx[l];
      if (a.out_fz) a.out_fz[i] = ofz[l];
      if (!(oratio[l] <= stats.max_overlap_ratio)) stats.max_overlap_ratio = oratio[l];
    }
  }
  return stats;
}
} // namespace

template <class Arch>
ContactStats WallKernel::operator()(Arch, const ContactLaw& law, const WallBatchArgs& a) const {
  using K = Wall::Kind;
  if (a.kind == K::face) return wall_batches<Arch, true, K::face>(law, a);
  if (a.vy)
    return a.kind == K::segment ? wall_batches<Arch, true, K::segment>(law, a)
                                : wall_batches<Arch, true, K::plane>(law, a);
  return a.kind == K::segment ? wall_batches<Arch, false, K::segment>(law, a)
                              : wall_batches<Arch, false, K::plane>(law, a);
}

template <class Arch> std::size_t NearKernel::operator()(Arch, const NearBatchArgs& a) const {
  // wall_near_list()'s distances and test lane by lane (wall_geometry.hpp): a segment's only
  // in a batch with a lane that its box test does not rule out.
  using B = Batch<Arch>;
  constexpr std::size_t W = B::size;
  alignas(64) bool in[W];
  const B zero(0.0), one(1.0), reach(a.reach), inf(std::numeric_limits<double>::infinity());
  std::size_t m = 0;
  for (std::size_t i = 0; i < a.count; i += W) {
    auto get = [&](const double* f) { return B::load_unaligned(f + i); };
    const B br = get(a.radius);
    B dist;
    if (a.kind == Wall::Kind::face) {
      dist = (get(a.y) - B(a.face_y)) * B(a.face_ny);
    } else if (a.kind == Wall::Kind::plane) {
      dist = (get(a.x) - B(a.px)) * B(a.nx) + (get(a.z) - B(a.pz)) * B(a.nz);
    } else {
      const B x = get(a.x), z = get(a.z), e = B(2.0) * (br + reach);
      const auto outside =
          (x < B(a.x0) - e) || (x > B(a.x1) + e) || (z < B(a.z0) - e) || (z > B(a.z1) + e);
      const auto sure = outside && (x - x == zero) && (z - z == zero); // (finite: x - x is 0)
      if (xsimd::all(sure)) {
        dist = inf;
      } else {
        const B ax(a.ax), az(a.az), abx(a.abx), abz(a.abz);
        B s = ((x - ax) * abx + (z - az) * abz) / B(a.ab2);
        s = xsimd::select(s < zero, zero, xsimd::select(s > one, one, s));
        const B dx = x - (ax + s * abx), dz = z - (az + s * abz);
        dist = xsimd::select(sure, inf, xsimd::sqrt(dx * dx + dz * dz));
      }
    }
    const auto within = !(dist > br + reach);
    within.store_aligned(in);
    const unsigned bits = lane_bits(within, in);
    append_range<W>(a.near + m, std::uint32_t(i), bits, in);
    m += std::size_t(__builtin_popcount(bits));
    if (bits == (1u << W) - 1u) continue; // all kept
    auto keep = [&](double* f) { xsimd::select(within, get(f), zero).store_unaligned(f + i); };
    keep(a.sx), keep(a.sz);
    if (a.sy) keep(a.sy);
    if (a.out_fx) keep(a.out_fx);
  }
  return m;
}

template <class Arch>
ContactStats FacesKernel::operator()(Arch, const ContactLaw& law, const FacesBatchArgs& a) const {
  using B = Batch<Arch>;
  using V = VecB3<Arch>;
  constexpr std::size_t W = B::size;
  ContactStats stats;
  alignas(64) bool in[W];
  const B zero(0.0), y0(a.face_y[0]), y1(a.face_y[1]), ny0(a.face_ny[0]), ny1(a.face_ny[1]);
  B deepest(0.0);
  const bool common = a.common_radius > 0.0;
  for (std::size_t i = 0; i < a.count; i += W) {
    auto get = [&](const double* f) { return B::load_unaligned(f + i); };
    auto put = [&](double* f, const B& x) { x.store_unaligned(f + i); };
    const B br = common ? B(a.common_radius) : get(a.radius), y = get(a.y);
    // wall_contact() of each face: the signed distance along its normal; touching iff below R.
    const B d0 = (y - y0) * ny0, d1 = (y - y1) * ny1;
    const auto t0 = d0 < br, t1 = d1 < br, t = t0 || t1;
    if (!xsimd::any(t)) {
      for (int f = 0; f < 2; ++f) {
        put(a.sx[f], zero), put(a.sy[f], zero), put(a.sz[f], zero);
        if (a.out_fx[f]) put(a.out_fx[f], zero);
      }
      continue;
    }
    const B dist = xsimd::select(t0, d0, d1);
    if (xsimd::any(t0 && t1) || xsimd::any(t && !(dist > zero))) {
      // Both faces touched, or a centre on or behind a face: the face kernel, face by face.
      alignas(64) std::uint32_t near[W];
      for (std::size_t l = 0; l < W; ++l) near[l] = std::uint32_t(i + l);
      for (int f = 0; f < 2; ++f) {
        WallBatchArgs one{};
        one.y = a.y, one.vx = a.vx, one.vy = a.vy, one.vz = a.vz;
        one.wx = a.wx, one.w = a.w, one.wz = a.wz, one.radius = a.radius, one.mass = a.mass;
        one.near = near, one.count = W;
        one.sx = a.sx[f], one.sy = a.sy[f], one.sz = a.sz[f];
        one.fx = a.fx, one.fy = a.fy, one.fz = a.fz, one.tx = a.tx, one.t = a.t, one.tz = a.tz;
        one.out_fx = a.out_fx[f];
        one.kind = Wall::Kind::face, one.face_y = a.face_y[f], one.face_ny = a.face_ny[f];
        one.dt = a.dt, one.update_shear = a.update_shear;
        merge(stats, wall_batches<Arch, true, Wall::Kind::face>(law, one));
      }
      continue;
    }
    // One face per lane (the one touched; the other face's values where neither is, unused).
    auto pick = [&](double* const* f) { return xsimd::select(t0, get(f[0]), get(f[1])); };
    V shear{pick(a.sx), pick(a.sy), pick(a.sz)};
    const auto [c, torque, delta] = wall_law<Arch>(
        law, br, common ? B(a.common_mass) : get(a.mass),
        V{zero, dist * xsimd::select(t0, ny0, ny1), zero}, dist, V{get(a.vx), get(a.vy), get(a.vz)},
        V{get(a.wx), get(a.w), get(a.wz)}, shear, a.update_shear, a.dt);
    // A lane apart from a face gets zero shear from it; a lane adds +0 where it touches
    // neither, which leaves its sums unchanged (contact_kernels.hpp).
    const std::array<Mask<Arch>, 2> touches{t0, t1};
    for (int f = 0; f < 2; ++f) {
      auto keep = [&](const B& x) { return xsimd::select(touches[f], x, zero); };
      put(a.sx[f], keep(shear.x)), put(a.sy[f], keep(shear.y)), put(a.sz[f], keep(shear.z));
      if (a.out_fx[f]) put(a.out_fx[f], keep(c.force.x));
    }
    auto add = [&](double* f, const B& x) { put(f, get(f) + xsimd::select(t, x, zero)); };
    add(a.fx, c.force.x), add(a.fz, c.force.z), add(a.fy, c.force.y);
    add(a.tx, torque.x), add(a.t, torque.y), add(a.tz, torque.z);
    t.store_aligned(in);
    stats.contacts += std::size_t(__builtin_popcount(lane_bits(t, in)));
    // Finite and positive; with a common radius the deepest overlap, divided once at the end
    // (add_lanes()).
    deepest = xsimd::max(deepest, xsimd::select(t, common ? delta : delta / br, zero));
  }
  join_deepest(stats, common ? deepest / B(a.common_radius) : deepest);
  return stats;
}

template <class Arch> std::size_t OwnedKernel::operator()(Arch, const OwnedArgs& a) const {
  // Sixteen pairs at a time on AVX-512 (a compress of their positions), eight on AVX2 (two
  // permutations from the table), one at a time without a branch otherwise; the rest one at a
  // time.
  std::size_t u = 0, m = 0;
  const std::uint32_t b = a.own_begin, span = a.own_span;
#if defined(__AVX512F__)
  if constexpr (std::is_same_v<Arch, xsimd::avx512f>) {
    const __m512i vb = _mm512_set1_epi32(int(b)), vs = _mm512_set1_epi32(int(span));
    const __m512i lanes = _mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
    for (; u + 16 <= a.count; u += 16) {
      const __m512i i = _mm512_loadu_si512(a.pi + u), j = _mm512_loadu_si512(a.pj + u);
      const __mmask16 in = _mm512_cmplt_epu32_mask(_mm512_sub_epi32(i, vb), vs) |
                           _mm512_cmplt_epu32_mask(_mm512_sub_epi32(j, vb), vs);
      _mm512_storeu_si512(a.out + m, _mm512_maskz_compress_epi32(
                                         in, _mm512_add_epi32(_mm512_set1_epi32(int(u)), lanes)));
      m += unsigned(__builtin_popcount(unsigned(in)));
    }
  }
#endif
#if defined(__AVX2__)
  if constexpr (std::is_same_v<Arch, xsimd::avx2>) {
    // (Unsigned x < span as signed after flipping the top bits of both.)
    const __m256i flip = _mm256_set1_epi32(int(0x80000000u)), vb = _mm256_set1_epi32(int(b));
    const __m256i vs = _mm256_xor_si256(_mm256_set1_epi32(int(span)), flip);
    for (; u + 8 <= a.count; u += 8) {
      const __m256i i = _mm256_loadu_si256((const __m256i*)(a.pi + u));
      const __m256i j = _mm256_loadu_si256((const __m256i*)(a.pj + u));
      auto below = [&](__m256i v) {
        return _mm256_cmpgt_epi32(vs, _mm256_xor_si256(_mm256_sub_epi32(v, vb), flip));
      };
      const unsigned in =
          unsigned(_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_or_si256(below(i), below(j)))));
      const __m256i first =
          _mm256_add_epi32(_mm256_set1_epi32(int(u)), _mm256_set_epi32(0, 0, 0, 0, 3, 2, 1, 0));
      store_selected(a.out + m, first, in & 15u);
      m += unsigned(__builtin_popcount(in & 15u));
      store_selected(a.out + m, _mm256_add_epi32(first, _mm256_set1_epi32(4)), in >> 4);
      m += unsigned(__builtin_popcount(in >> 4));
    }
  }
#endif
  for (; u < a.count; ++u) {
    a.out[m] = std::uint32_t(u);
    m += a.pi[u] - b < span || a.pj[u] - b < span ? 1 : 0;
  }
  return m;
}

template <class Arch> std::size_t CandidateKernel::operator()(Arch, const CandidateArgs& a) const {
  using B = Batch<Arch>;
  constexpr std::size_t W = B::size;
  alignas(64) bool in[W];
  const B skin(a.skin);
  std::size_t used = 0;
  for (std::size_t c = 0; c < a.cells; ++c) {
    const std::uint32_t* h = a.shells + 5 * c;
    const std::uint32_t first = h[0], last = h[1], own_end = h[2], up_begin = h[3], up_end = h[4];
    for (std::uint32_t i = first; i < last; ++i) {
      const B xi(a.xs[i]), zi(a.zs[i]), ri(a.rs[i]);
      const std::uint32_t idi = a.ids[i];
      // candidate() on a run's particles b0 .. b1, a batch at a time (the lanes past b1 left
      // out: the arrays are readable a batch beyond their ends).
      auto run = [&](std::uint32_t b0, std::uint32_t b1) {
        for (std::uint32_t b = b0; b < b1; b += W) {
          const B dx = xi - B::load_unaligned(a.xs + b), dz = zi - B::load_unaligned(a.zs + b);
          const B cut = ri + B::load_unaligned(a.rs + b) + skin;
          const auto near = dx * dx + dz * dz < cut * cut;
          near.store_aligned(in);
          unsigned bits = lane_bits(near, in);
          if (b1 - b < W) bits &= (1u << (b1 - b)) - 1u;
          append_keys<W>(a.out + used, idi, a.ids + b, bits);
          used += std::size_t(__builtin_popcount(bits));
        }
      };
      run(i + 1, own_end);
      run(up_begin, up_end);
    }
  }
  return used;
}

template <class Arch>
ContactStats PairKernel::operator()(Arch, const ContactLaw& law, const PairBatchArgs& a) const {
  const bool owners = a.own_begin != 0 || a.own_span != UINT32_MAX;
  const bool spatial = a.y != nullptr;
  const ContactStats stats = spatial ? (owners ? pair_batches<Arch, true, true>(law, a)
                                               : pair_batches<Arch, true, false>(law, a))
                                     : (owners ? pair_batches<Arch, false, true>(law, a)
                                               : pair_batches<Arch, false, false>(law, a));
#if defined(__AVX512F__)
  if constexpr (std::is_same_v<Arch, xsimd::avx512f>)
    if (a.rows) spatial ? rows_to_forces<true>(a) : rows_to_forces<false>(a);
#endif
  return stats;
}

} // namespace silo
