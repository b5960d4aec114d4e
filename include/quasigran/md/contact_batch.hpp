#pragma once
// The SIMD plumbing of the MD force loop: one pair per lane (8 doubles with AVX-512, 4 with AVX2,
// 2 otherwise; the lane types are in include/quasigran/core/lanes.hpp), gathers of grain data,
// loads and stores of the pair arrays. The contact law itself is not here: the loop runs
// qg::update_contact (include/quasigran/core/contact_law.hpp), the template that also gives the
// scalar law, instantiated on the lane type Pd. Test ContactBatch.MatchesUpdateContact checks
// the two instantiations against each other (they may differ by round-off only: the compiler may
// schedule or contract the vector arithmetic differently).
#include "quasigran/core/contact_law.hpp"

#include <cstring>
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace qg::md::simd {

using lanes::kLanes;
using lanes::Pd;
using lanes::Pm;
using lanes::any;
using lanes::max;
using lanes::select;
using lanes::sqrt;

inline Pd splat(double x) { return lanes::splat<Pd>(x); }
inline Pd load(const double* p) {
  Pd v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store(double* p, const Pd& v) { std::memcpy(p, &v, sizeof v); }
inline int count(const Pm& m) {
  int out = 0;
  for (int k = 0; k < kLanes; ++k) out += m[k] != 0;
  return out;
}
inline Pm mask_of(const Pd& flag) { return flag != 0.0; }  // flags stored as 0.0 / 1.0
inline Pd flag_of(const Pm& m) { return select(m, splat(1.0), splat(0.0)); }

// Rounds towards zero (as a conversion to long long would, for |x| < 2^63).
inline Pd trunc(const Pd& x) {
#if defined(QG_LANES_AVX512)
  const __m512d v = reinterpret_cast<__m512d>(x);
  return reinterpret_cast<Pd>(_mm512_mask_roundscale_pd(v, 0xff, v, _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC));
#elif defined(__AVX2__)
  return reinterpret_cast<Pd>(_mm256_round_pd(reinterpret_cast<__m256d>(x), _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC));
#else
  Pd out{};
  for (int k = 0; k < kLanes; ++k) out[k] = static_cast<double>(static_cast<long long>(x[k]));
  return out;
#endif
}

// Components c of base[idx[k]] (Vec3 arrays: 3 doubles per element), for kLanes indices.
inline void gather3(const Vec3* base, const int* idx, Pd out[3]) {
  const double* b = base->data();
#if defined(QG_LANES_AVX512)
  __m256i i = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(idx));
  i = _mm256_add_epi32(_mm256_add_epi32(i, i), i);
  for (int c = 0; c < 3; ++c)
    out[c] = reinterpret_cast<Pd>(_mm512_mask_i32gather_pd(_mm512_setzero_pd(), 0xff, i, b + c, 8));
#elif defined(__AVX2__)
  __m128i i = _mm_loadu_si128(reinterpret_cast<const __m128i*>(idx));
  i = _mm_add_epi32(_mm_add_epi32(i, i), i);
  // (The masked form, with a full mask: GCC 12's plain form trips -Wmaybe-uninitialized.)
  const __m256d all = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
  for (int c = 0; c < 3; ++c)
    out[c] = reinterpret_cast<Pd>(_mm256_mask_i32gather_pd(_mm256_setzero_pd(), b + c, i, all, 8));
#else
  for (int c = 0; c < 3; ++c) {  // (through an array: lane writes trip GCC 12's -Wmaybe-uninitialized)
    double lane[kLanes];
    for (int k = 0; k < kLanes; ++k) lane[k] = b[3 * idx[k] + c];
    out[c] = load(lane);
  }
#endif
}
inline Pd gather(const double* base, const int* idx) {
#if defined(QG_LANES_AVX512)
  return reinterpret_cast<Pd>(_mm512_mask_i32gather_pd(
      _mm512_setzero_pd(), 0xff, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(idx)), base, 8));
#elif defined(__AVX2__)
  return reinterpret_cast<Pd>(_mm256_mask_i32gather_pd(_mm256_setzero_pd(), base,
                                                        _mm_loadu_si128(reinterpret_cast<const __m128i*>(idx)),
                                                        _mm256_castsi256_pd(_mm256_set1_epi64x(-1)), 8));
#else
  double lane[kLanes];
  for (int k = 0; k < kLanes; ++k) lane[k] = base[idx[k]];
  return load(lane);
#endif
}

// The contact law's lane-wise inputs, history and outputs (contact_law.hpp), for Pd lanes.
using V3 = lanes::L3<Pd>;
using BatchInput = ContactInput<Pd>;
using BatchHistory = ContactState<Pd>;
using BatchResponse = ContactOutput<Pd>;

}  // namespace qg::md::simd
