#pragma once
// qg::update_contact for a batch of pairs at once, one pair per SIMD lane: the MD force loop's
// kernel. Every lane follows update_contact (include/quasigran/core/contact_law.hpp) operation by
// operation: the same formulas in the same order, branches turned into per-lane selections, so
// each lane gives update_contact's result up to the compiler's fused multiply-adds (round-off;
// test ContactBatch.MatchesUpdateContact checks every output against update_contact). The law
// stays defined by update_contact: change it there and here together.
//
// Lanes: 8 doubles with AVX-512, 4 with AVX, 2 otherwise (GCC/Clang vector extensions; the few
// operations they lack, sqrt, truncation and gathers, use the ISA's intrinsics or a lane loop).
#include "quasigran/core/contact_law.hpp"

#include <cstring>
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace qg::md::simd {

#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
inline constexpr int kLanes = 8;
#elif defined(__AVX2__)
inline constexpr int kLanes = 4;
#else
inline constexpr int kLanes = 2;
#endif

using Pd = double __attribute__((vector_size(8 * kLanes)));
using Pm = decltype(Pd{} < Pd{});  // lane mask: all bits set or none

inline Pd splat(double x) { return Pd{} + x; }
inline Pd load(const double* p) {
  Pd v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store(double* p, const Pd& v) { std::memcpy(p, &v, sizeof v); }
inline Pd select(const Pm& m, const Pd& a, const Pd& b) { return m ? a : b; }
inline bool any(const Pm& m) {
  bool out = false;
  for (int k = 0; k < kLanes; ++k) out |= m[k] != 0;
  return out;
}
inline int count(const Pm& m) {
  int out = 0;
  for (int k = 0; k < kLanes; ++k) out += m[k] != 0;
  return out;
}
inline Pm mask_of(const Pd& flag) { return flag != 0.0; }  // flags stored as 0.0 / 1.0
inline Pd flag_of(const Pm& m) { return select(m, splat(1.0), splat(0.0)); }

inline Pd sqrt(const Pd& x) {
#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
  // (The masked forms, with a full mask: GCC 12's plain forms trip -Wmaybe-uninitialized.)
  const __m512d v = reinterpret_cast<__m512d>(x);
  return reinterpret_cast<Pd>(_mm512_mask_sqrt_pd(v, 0xff, v));
#elif defined(__AVX2__)
  return reinterpret_cast<Pd>(_mm256_sqrt_pd(reinterpret_cast<__m256d>(x)));
#elif defined(__SSE2__)
  return reinterpret_cast<Pd>(_mm_sqrt_pd(reinterpret_cast<__m128d>(x)));
#else
  Pd out;
  for (int k = 0; k < kLanes; ++k) out[k] = std::sqrt(x[k]);
  return out;
#endif
}
// Rounds towards zero (as a conversion to long long would, for |x| < 2^63).
inline Pd trunc(const Pd& x) {
#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
  const __m512d v = reinterpret_cast<__m512d>(x);
  return reinterpret_cast<Pd>(_mm512_mask_roundscale_pd(v, 0xff, v, _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC));
#elif defined(__AVX2__)
  return reinterpret_cast<Pd>(_mm256_round_pd(reinterpret_cast<__m256d>(x), _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC));
#else
  Pd out;
  for (int k = 0; k < kLanes; ++k) out[k] = static_cast<double>(static_cast<long long>(x[k]));
  return out;
#endif
}
inline Pd max(const Pd& a, const Pd& b) { return select(a < b, b, a); }  // std::max(a, b) lane-wise

// Components c of base[idx[k]] (Vec3 arrays: 3 doubles per element), for kLanes indices.
inline void gather3(const Vec3* base, const int* idx, Pd out[3]) {
  const double* b = base->data();
#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
  __m256i i = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(idx));
  i = _mm256_add_epi32(_mm256_add_epi32(i, i), i);
  for (int c = 0; c < 3; ++c)
    out[c] = reinterpret_cast<Pd>(_mm512_mask_i32gather_pd(_mm512_setzero_pd(), 0xff, i, b + c, 8));
#elif defined(__AVX2__)
  __m128i i = _mm_loadu_si128(reinterpret_cast<const __m128i*>(idx));
  i = _mm_add_epi32(_mm_add_epi32(i, i), i);
  for (int c = 0; c < 3; ++c) out[c] = reinterpret_cast<Pd>(_mm256_i32gather_pd(b + c, i, 8));
#else
  for (int k = 0; k < kLanes; ++k)
    for (int c = 0; c < 3; ++c) out[c][k] = b[3 * idx[k] + c];
#endif
}
inline Pd gather(const double* base, const int* idx) {
#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
  return reinterpret_cast<Pd>(_mm512_mask_i32gather_pd(
      _mm512_setzero_pd(), 0xff, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(idx)), base, 8));
#elif defined(__AVX2__)
  return reinterpret_cast<Pd>(_mm256_i32gather_pd(base, _mm_loadu_si128(reinterpret_cast<const __m128i*>(idx)), 8));
#else
  Pd out;
  for (int k = 0; k < kLanes; ++k) out[k] = base[idx[k]];
  return out;
#endif
}

// A 3-vector of lanes.
struct V3 {
  Pd x, y, z;
};
inline V3 operator+(const V3& a, const V3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator-(const V3& a, const V3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 operator*(const Pd& s, const V3& a) { return {s * a.x, s * a.y, s * a.z}; }
inline V3 operator/(const V3& a, const Pd& s) { return {a.x / s, a.y / s, a.z / s}; }
// Eigen's order: (a0 b0 + a1 b1) + a2 b2, and its cross product.
inline Pd dot(const V3& a, const V3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V3 cross(const V3& a, const V3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline V3 select(const Pm& m, const V3& a, const V3& b) {
  return {select(m, a.x, b.x), select(m, a.y, b.y), select(m, a.z, b.z)};
}
inline V3 zero3() { return {Pd{}, Pd{}, Pd{}}; }

// Inputs of update_contact, lane-wise.
struct BatchInput {
  V3 r;            // x_j - x_i, shortest image
  Pd ri, rj;       // radii
  Pd r_eff;        // ri rj / (ri + rj), as pair_geometry computes it
  V3 dv, wi, wj;   // relative velocity (minus the affine field), angular velocities
  Pd m_red;        // reduced mass
};
// ContactHistory, lane-wise (in and out). touching / sliding: masks.
struct BatchHistory {
  V3 ft, n;
  Pd kt;
  Pm touching, sliding;
};
// ContactResponse, lane-wise, with the torques as t = n x ft: torque_i = -(ri - h/2) t,
// torque_j = -(rj - h/2) t.
struct BatchResponse {
  V3 f, t;
  Pd h, fn_el, kn, fn_viscous;
};

// update_contact(law, friction, r, ri, rj, dv, wi, wj, m_red, dt, hist) for every lane.
[[gnu::always_inline]] inline BatchResponse update_contact_batch(const HertzMindlin& law, bool friction,
                                                                  const BatchInput& in, double dt,
                                                                  BatchHistory& hist) {
  BatchResponse out;
  const Pd zero = Pd{};
  const Pd sum_r = in.ri + in.rj;
  const Pm closed = dot(in.r, in.r) < sum_r * sum_r;  // open lanes: history forgotten, no force
  // pair_geometry
  const Pd dist = simd::sqrt(dot(in.r, in.r));
  const V3 n = in.r / dist;
  const Pd h = in.ri + in.rj - dist;
  const Pd lever_i = in.ri - 0.5 * h, lever_j = in.rj - 0.5 * h;
  // HertzNormal::force_and_stiffness
  const Pd kn = splat(2.0 * law.normal.e_star) * simd::sqrt(in.r_eff * h);
  const Pd fn_el = 2.0 / 3.0 * kn * h;
  const V3 v_rel = in.dv - cross(lever_i * in.wi + lever_j * in.wj, n);
  const Pd vn = dot(v_rel, n);
  Pd fn = fn_el;
  if (law.damping.zeta > 0)
    fn = simd::max(zero, fn - splat(2.0 * law.damping.zeta) * simd::sqrt(in.m_red * kn) * vn);
  out.fn_viscous = select(closed, fn - fn_el, zero);
  V3 f = fn * n;
  V3 t = zero3();
  if (friction) {
    const Pd kt = law.tangential.kt_over_kn * kn;
    // MindlinTangential::rotate (no twist), then twist_about
    const V3 k = cross(hist.n, n);
    const Pd c = dot(hist.n, n);
    V3 ft = c * hist.ft + cross(k, hist.ft) + (dot(k, hist.ft) / (1.0 + c)) * k;
    ft = ft - dot(n, ft) * n;
    const Pd phi = 0.5 * dt * dot(in.wi + in.wj, n);
    const Pd th = 0.5 * phi, t2 = th * th;
    ft = ((1.0 - t2) * ft + 2.0 * th * cross(n, ft)) / (1.0 + t2);
    ft = select(hist.touching, ft, zero3());
    const Pd kt_old = select(hist.touching, hist.kt, kt);
    // MindlinTangential::update
    const V3 dut = splat(dt) * (v_rel - vn * n);
    ft = select(kt < kt_old, (kt / kt_old) * ft, ft);
    ft = ft - kt * dut;
    const Pd limit = law.tangential.mu * fn_el;
    const Pd f2 = dot(ft, ft);
    const Pm sliding = f2 > limit * limit;
    ft = select(sliding, select(f2 > 0.0, limit / simd::sqrt(f2), zero) * ft, ft);
    hist.ft = select(closed, ft, zero3());
    hist.kt = select(closed, kt, zero);
    hist.sliding = closed & sliding;
    f = f + ft;
    t = cross(n, ft);
  } else {
    hist.ft = select(closed, hist.ft, zero3());
    hist.kt = select(closed, hist.kt, zero);
    hist.sliding = closed & hist.sliding;
  }
  hist.n = select(closed, n, zero3());
  hist.touching = closed;
  out.f = select(closed, f, zero3());
  out.t = select(closed, t, zero3());
  out.h = select(closed, h, zero);
  out.fn_el = select(closed, fn_el, zero);
  out.kn = select(closed, kn, zero);
  return out;
}

}  // namespace qg::md::simd
