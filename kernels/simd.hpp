#pragma once
// SIMD batches for the contact law: a batch of planar vectors (x and z lanes) with the same
// operators as Vec2 (and VecB3, of 3-vectors, with those of Vec3), so that hertz_mindlin<VecB<A>,
// batch<double, A>, batch<double, A>> evaluates a batch of contacts lane by lane exactly as
// hertz_mindlin<Vec2, double> does one (the same IEEE operations in the same order; no fused
// multiply-add, no approximate reciprocal or root). Uses the xsimd 8.1 API (Debian's).
#include <xsimd/xsimd.hpp>

namespace silo {

template <class A> using Batch = xsimd::batch<double, A>;
template <class A> using Mask = xsimd::batch_bool<double, A>;

// IEEE negation (the sign bit flipped). xsimd's unary minus is 0 - x on AVX-512, which
// turns -0 into +0 where the scalar code's negation gives -0: zeros that later decide a sign.
template <class A> inline Batch<A> neg(const Batch<A>& x) {
  return xsimd::bitwise_xor(x, Batch<A>(-0.0));
}

template <class A> struct VecB { Batch<A> x = Batch<A>(0.0), z = Batch<A>(0.0); };

template <class A> inline VecB<A> operator+(const VecB<A>& a, const VecB<A>& b) {
  return {a.x + b.x, a.z + b.z};
}
template <class A> inline VecB<A> operator-(const VecB<A>& a, const VecB<A>& b) {
  return {a.x - b.x, a.z - b.z};
}
template <class A> inline VecB<A> operator*(const Batch<A>& s, const VecB<A>& a) {
  return {s * a.x, s * a.z};
}
template <class A> inline VecB<A> operator*(double s, const VecB<A>& a) {
  return Batch<A>(s) * a;
}
template <class A> inline VecB<A> operator-(const VecB<A>& a) {
  return {neg(a.x), neg(a.z)};
}
template <class A> inline VecB<A> operator/(const VecB<A>& a, const Batch<A>& s) {
  return {a.x / s, a.z / s};
}
template <class A> inline Batch<A> dot(const VecB<A>& a, const VecB<A>& b) {
  return a.x * b.x + a.z * b.z;
}
template <class A> inline Batch<A> cross(const VecB<A>& a, const VecB<A>& b) {
  return a.z * b.x - a.x * b.z;
}
template <class A> inline VecB<A> cross(const Batch<A>& wy, const VecB<A>& a) {
  return {wy * a.z, neg(wy * a.x)};
}
template <class A> inline VecB<A> where(const Mask<A>& c, const VecB<A>& a, const VecB<A>& b) {
  return {xsimd::select(c, a.x, b.x), xsimd::select(c, a.z, b.z)};
}

// A batch of 3-vectors (the quasi-2D model), with the operations of Vec3 in its order.
template <class A> struct VecB3 {
  Batch<A> x = Batch<A>(0.0), y = Batch<A>(0.0), z = Batch<A>(0.0);
};

template <class A> inline VecB3<A> operator+(const VecB3<A>& a, const VecB3<A>& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <class A> inline VecB3<A> operator-(const VecB3<A>& a, const VecB3<A>& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <class A> inline VecB3<A> operator*(const Batch<A>& s, const VecB3<A>& a) {
  return {s * a.x, s * a.y, s * a.z};
}
template <class A> inline VecB3<A> operator*(double s, const VecB3<A>& a) {
  return Batch<A>(s) * a;
}
template <class A> inline VecB3<A> operator-(const VecB3<A>& a) {
  return {neg(a.x), neg(a.y), neg(a.z)};
}
template <class A> inline VecB3<A> operator/(const VecB3<A>& a, const Batch<A>& s) {
  return {a.x / s, a.y / s, a.z / s};
}
template <class A> inline Batch<A> dot(const VecB3<A>& a, const VecB3<A>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <class A> inline VecB3<A> cross(const VecB3<A>& a, const VecB3<A>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class A> inline VecB3<A> where(const Mask<A>& c, const VecB3<A>& a, const VecB3<A>& b) {
  return {xsimd::select(c, a.x, b.x), xsimd::select(c, a.y, b.y), xsimd::select(c, a.z, b.z)};
}

} // namespace silo

// where() and any_lane() on plain batches must be found by argument-dependent lookup from the
// contact law's template (kernels/hertz_mindlin.hpp knows nothing of xsimd), so they live in
// xsimd's namespace, where the batch types do.
namespace xsimd {
template <class A>
inline batch<double, A> where(const batch_bool<double, A>& c, const batch<double, A>& a,
                              const batch<double, A>& b) {
  return select(c, a, b);
}
template <class A> inline bool any_lane(const batch_bool<double, A>& c) {
  return any(c);
}
} // namespace xsimd
