#pragma once
// Lane types for the contact law (include/quasigran/core/contact_law.hpp), which is written once
// as templates over the lane type T:
//   - T = double: one pair (the scalar law, qg::update_contact; mask type bool);
//   - T = lanes::Pd: one pair per SIMD lane, 8 doubles with AVX-512, 4 with AVX2, 2 otherwise
//     (GCC/Clang vector extensions; mask type lanes::Pm, all bits set or none per lane).
// The law uses only what is defined here for both: arithmetic (a double operand is broadcast),
// comparisons giving a mask_t<T>, & | ~ on masks, select(mask, a, b), sqrt, max, any, splat<T>,
// and the 3-vector of lanes L3<T> (+, -, lane * vector, / lane, dot, cross, select).
// The MD engine's gathers, loads and stores stay in include/quasigran/md/contact_batch.hpp.
#include <cmath>
#include <type_traits>
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace qg::lanes {

#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
#define QG_LANES_AVX512 1
inline constexpr int kLanes = 8;
#elif defined(__AVX2__)
inline constexpr int kLanes = 4;
#else
inline constexpr int kLanes = 2;
#endif

using Pd = double __attribute__((vector_size(8 * kLanes)));
using Pm = decltype(Pd{} < Pd{});  // lane mask: all bits set or none

// The mask type of lane type T: bool for double, Pm for Pd.
template <class T>
using mask_t = decltype(T{} < T{});

// x in every lane (x itself for a double).
template <class T>
[[gnu::always_inline]] inline T splat(double x) {
  if constexpr (std::is_same_v<T, double>)
    return x;
  else
    return T{} + x;
}

// --- scalar lanes -------------------------------------------------------------------------
[[gnu::always_inline]] inline double select(bool m, double a, double b) { return m ? a : b; }
[[gnu::always_inline]] inline double sqrt(double x) { return std::sqrt(x); }
[[gnu::always_inline]] inline double max(double a, double b) { return a < b ? b : a; }  // std::max
[[gnu::always_inline]] inline bool any(bool m) { return m; }

// --- SIMD lanes ---------------------------------------------------------------------------
[[gnu::always_inline]] inline Pd select(const Pm& m, const Pd& a, const Pd& b) { return m ? a : b; }
[[gnu::always_inline]] inline Pd sqrt(const Pd& x) {
#if defined(QG_LANES_AVX512)
  // (The masked forms, with a full mask: GCC 12's plain forms trip -Wmaybe-uninitialized.)
  const __m512d v = reinterpret_cast<__m512d>(x);
  return reinterpret_cast<Pd>(_mm512_mask_sqrt_pd(v, 0xff, v));
#elif defined(__AVX2__)
  return reinterpret_cast<Pd>(_mm256_sqrt_pd(reinterpret_cast<__m256d>(x)));
#elif defined(__SSE2__)
  return reinterpret_cast<Pd>(_mm_sqrt_pd(reinterpret_cast<__m128d>(x)));
#else
  Pd out{};
  for (int k = 0; k < kLanes; ++k) out[k] = std::sqrt(x[k]);
  return out;
#endif
}
[[gnu::always_inline]] inline Pd max(const Pd& a, const Pd& b) { return select(a < b, b, a); }  // std::max lane-wise
[[gnu::always_inline]] inline bool any(const Pm& m) {
  bool out = false;
  for (int k = 0; k < kLanes; ++k) out |= m[k] != 0;
  return out;
}

// --- 3-vector of lanes ----------------------------------------------------------------------
template <class T>
struct L3 {
  T x, y, z;
};
template <class T>
[[gnu::always_inline]] inline L3<T> operator+(const L3<T>& a, const L3<T>& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <class T>
[[gnu::always_inline]] inline L3<T> operator-(const L3<T>& a, const L3<T>& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <class T>
[[gnu::always_inline]] inline L3<T> operator*(const T& s, const L3<T>& a) {
  return {s * a.x, s * a.y, s * a.z};
}
template <class T>
[[gnu::always_inline]] inline L3<T> operator/(const L3<T>& a, const T& s) {
  return {a.x / s, a.y / s, a.z / s};
}
// (a0 b0 + a1 b1) + a2 b2; the cross product as Eigen's.
template <class T>
[[gnu::always_inline]] inline T dot(const L3<T>& a, const L3<T>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <class T>
[[gnu::always_inline]] inline L3<T> cross(const L3<T>& a, const L3<T>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class T>
[[gnu::always_inline]] inline L3<T> select(const mask_t<T>& m, const L3<T>& a, const L3<T>& b) {
  return {select(m, a.x, b.x), select(m, a.y, b.y), select(m, a.z, b.z)};
}
template <class T>
[[gnu::always_inline]] inline L3<T> zero3() {
  return {T{}, T{}, T{}};
}

}  // namespace qg::lanes
