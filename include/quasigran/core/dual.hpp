#pragma once
// A third lane type for the contact law's templates (contact_law.hpp): forward-mode derivatives.
// Dual<N> carries a value and its derivatives along N input directions; running update_contact
// on it gives a contact's forces and their exact Jacobian in one pass. The static path uses it for
// the tangent of the law taken in sub-steps (incremental.cpp), where no closed form is written.
// Masks are plain bools (comparisons look at the values), so a branch or a Coulomb projection
// picks the side the value is on and differentiates that side, as the law's derivative does.
#include <array>
#include <cmath>

namespace qg::lanes {

template <int N>
struct Dual {
  double v = 0;                 // value
  std::array<double, N> d{};    // derivatives along the N seeded inputs
  Dual() = default;
  Dual(double x) : v(x) {}      // a constant (implicit: the law mixes doubles in)
  static Dual seed(double x, int i) {
    Dual r(x);
    r.d[i] = 1;
    return r;
  }

  friend Dual operator+(const Dual& a, const Dual& b) {
    Dual r(a.v + b.v);
    for (int i = 0; i < N; ++i) r.d[i] = a.d[i] + b.d[i];
    return r;
  }
  friend Dual operator-(const Dual& a, const Dual& b) {
    Dual r(a.v - b.v);
    for (int i = 0; i < N; ++i) r.d[i] = a.d[i] - b.d[i];
    return r;
  }
  friend Dual operator-(const Dual& a) { return Dual{} - a; }
  friend Dual operator*(const Dual& a, const Dual& b) {
    Dual r(a.v * b.v);
    for (int i = 0; i < N; ++i) r.d[i] = a.d[i] * b.v + a.v * b.d[i];
    return r;
  }
  friend Dual operator*(double s, const Dual& a) {
    Dual r(s * a.v);
    for (int i = 0; i < N; ++i) r.d[i] = s * a.d[i];
    return r;
  }
  friend Dual operator*(const Dual& a, double s) { return s * a; }
  friend Dual operator/(const Dual& a, const Dual& b) {
    const double q = a.v / b.v;
    Dual r(q);
    for (int i = 0; i < N; ++i) r.d[i] = (a.d[i] - q * b.d[i]) / b.v;
    return r;
  }
  friend Dual operator/(const Dual& a, double s) {
    Dual r(a.v / s);
    for (int i = 0; i < N; ++i) r.d[i] = a.d[i] / s;
    return r;
  }
  friend bool operator<(const Dual& a, const Dual& b) { return a.v < b.v; }
  friend bool operator>(const Dual& a, const Dual& b) { return a.v > b.v; }
  friend bool operator<=(const Dual& a, const Dual& b) { return a.v <= b.v; }
  friend bool operator>=(const Dual& a, const Dual& b) { return a.v >= b.v; }
};

// The lane functions of lanes.hpp for Dual (declared before the law's templates use them).
template <int N>
inline Dual<N> select(bool m, const Dual<N>& a, const Dual<N>& b) {
  return m ? a : b;
}
// sqrt with the derivative 1 / (2 sqrt x); zero derivative at x = 0 (the law takes square roots
// of positive deflections and norms only; at 0 the value is what matters).
template <int N>
inline Dual<N> sqrt(const Dual<N>& x) {
  Dual<N> r(std::sqrt(x.v));
  const double s = r.v > 0 ? 0.5 / r.v : 0.0;
  for (int i = 0; i < N; ++i) r.d[i] = s * x.d[i];
  return r;
}
template <int N>
inline Dual<N> max(const Dual<N>& a, const Dual<N>& b) {
  return a.v < b.v ? b : a;
}

}  // namespace qg::lanes
