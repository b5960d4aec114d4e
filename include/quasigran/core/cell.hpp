#pragma once
// Orthorhombic periodic cell. Strains use soil-mechanics signs: shrinking is positive.
#include "quasigran/core/lanes.hpp"
#include "quasigran/core/types.hpp"

#include <cmath>

namespace qg {

// The nearest integer, ties to even, of a double or of each SIMD lane (lanes::Pd).
[[gnu::always_inline]] inline double nearest_integer(double q) { return std::nearbyint(q); }
[[gnu::always_inline]] inline lanes::Pd nearest_integer(const lanes::Pd& q) {
#if defined(QG_LANES_AVX512)
  const __m512d v = reinterpret_cast<__m512d>(q);
  return reinterpret_cast<lanes::Pd>(_mm512_mask_roundscale_pd(v, 0xff, v, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC));
#elif defined(__AVX2__)  // 4 lanes (lanes.hpp)
  return reinterpret_cast<lanes::Pd>(
      _mm256_round_pd(reinterpret_cast<__m256d>(q), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC));
#elif defined(__SSE4_1__)  // 2 lanes
  return reinterpret_cast<lanes::Pd>(
      _mm_round_pd(reinterpret_cast<__m128d>(q), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC));
#else
  lanes::Pd out{};
  for (int k = 0; k < lanes::kLanes; ++k) out[k] = std::nearbyint(q[k]);
  return out;
#endif
}

// The minimum-image rule, the one definition of it: the component d of a separation along an
// axis of period L, minus the multiple of L nearest to it, the multiple d * (1 / L) rounded to
// nearest, ties to even (inv_L = 1 / L, a product rather than a division: the MD force kernel
// takes it once per step). On a double (Cell::min_image) or on SIMD lanes, one pair per lane
// (the force kernel), so that both pick the same image for every pair, ties included. A tie has
// two images of equal length: a pair half a cell apart, beyond contact range in any cell wider
// than two diameters.
template <class T>
[[gnu::always_inline]] inline T min_image_component(const T& d, double L, double inv_L) {
  return d - L * nearest_integer(d * inv_L);
}

struct Cell {
  Vec3 L{1, 1, 1};   // current edge lengths
  Vec3 L0{1, 1, 1};  // reference lengths, for eps_a = (L0_1 - L_1) / L0_1

  double volume() const { return L.prod(); }
  double volume0() const { return L0.prod(); }

  // Shortest periodic image of a separation vector (min_image_component on each axis).
  Vec3 min_image(Vec3 d) const {
    for (int a = 0; a < 3; ++a) d[a] = min_image_component(d[a], L[a], 1.0 / L[a]);
    return d;
  }
  // Position folded into [0, L).
  Vec3 wrap(Vec3 x) const {
    for (int a = 0; a < 3; ++a) {
      if (x[a] >= 0.0 && x[a] < L[a]) continue;  // the common case in MD: no division
      x[a] -= L[a] * std::floor(x[a] / L[a]);
      if (x[a] >= L[a]) x[a] = 0.0;  // floor round-off at the upper face
    }
    return x;
  }
  Vec3 strain() const { return (L0 - L).cwiseQuotient(L0); }
  double volumetric_strain() const { return (volume0() - volume()) / volume0(); }
};

}  // namespace qg
