#pragma once
// The Hertz–Mindlin contact law of SPEC §2, written once. The MD force loop runs it every step;
// the static solver calls the same functions for the contact stiffnesses (KN, KT) and forces.
// It is split like LAMMPS's granular sub-models: normal (Hertz), damping (viscous), tangential
// (Mindlin with Coulomb cap), each a small value type.
// The arithmetic of a contact step is written once, as templates over the lane type T
// (include/quasigran/core/lanes.hpp): T = double for one pair (qg::update_contact with Vec3
// arguments, used by the static solver and the tests), T = lanes::Pd for one pair per SIMD lane
// (the MD force loop, include/quasigran/md/contact_batch.hpp), T = lanes::Dual<N> for one pair with
// its derivatives (dual.hpp: the static path's sub-stepped tangent). Branches that depend on the pair
// are per-lane selections (select(mask, a, b)); only switches common to all lanes (friction,
// damping) are `if`s.
#include "quasigran/core/dual.hpp"  // before the templates below: their qualified lanes:: calls see it
#include "quasigran/core/lanes.hpp"
#include "quasigran/core/material.hpp"
#include "quasigran/core/types.hpp"

#include <algorithm>
#include <cmath>

namespace qg {

using lanes::L3;
using lanes::mask_t;

// Vec3 <-> the 3-vector of one lane, for the scalar instantiations.
[[gnu::always_inline]] inline L3<double> to_l3(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
[[gnu::always_inline]] inline Vec3 to_vec3(const L3<double>& v) { return Vec3(v.x, v.y, v.z); }

// Hertz elastic normal force between spheres of the same material:
// FN = (4/3) E* sqrt(R*) h^(3/2), E* = Et/2, R* = Ri Rj / (Ri + Rj).
// (Equal spheres of diameter a: FN = Et sqrt(a)/3 h^(3/2), KN = Et sqrt(a)/2 h^(1/2).)
struct HertzNormal {
  double e_star = 0.0;
  double force(double h, double r_eff) const {
    return h > 0.0 ? 4.0 / 3.0 * e_star * std::sqrt(r_eff) * h * std::sqrt(h) : 0.0;
  }
  double stiffness(double h, double r_eff) const { return h > 0.0 ? closed_stiffness(h, r_eff) : 0.0; }
  // KN of a closed contact (h > 0), any lane type.
  template <class T>
  [[gnu::always_inline]] T closed_stiffness(const T& h, const T& r_eff) const {
    return 2.0 * e_star * lanes::sqrt(r_eff * h);
  }
  // Both at once with one square root: FN = (2/3) KN h (h > 0), any lane type.
  template <class T>
  [[gnu::always_inline]] void force_and_stiffness(const T& h, const T& r_eff, T& fn, T& kn) const {
    kn = closed_stiffness(h, r_eff);
    fn = 2.0 / 3.0 * kn * h;
  }
  // Deflection that carries a given force (inverse of force()).
  double deflection(double fn, double r_eff) const {
    return std::cbrt(std::pow(fn / (4.0 / 3.0 * e_star * std::sqrt(r_eff)), 2.0));
  }
};

// Normal viscous force zeta * 2 sqrt(m_red KN) * dh/dt: zeta is the fraction of critical damping
// of the linearised contact oscillator.
struct ViscousDamping {
  double zeta = 0.0;
  template <class T>
  [[gnu::always_inline]] T coefficient(const T& kn, const T& m_red) const {
    return 2.0 * zeta * lanes::sqrt(m_red * kn);
  }
};

// Carries a tangent vector from the contact frame of n_old to that of n_new: the Rodrigues
// rotation about k = n_old x n_new, written without the angle,
// R v = c v + k x v + (k.v) k / (1 + c), exact for unit vectors with c = n_old.n_new > -1.
template <class T>
[[gnu::always_inline]] inline L3<T> carry_frame(const L3<T>& v, const L3<T>& n_old, const L3<T>& n_new) {
  const L3<T> k = lanes::cross(n_old, n_new);
  const T c = lanes::dot(n_old, n_new);
  return c * v + lanes::cross(k, v) + (lanes::dot(k, v) / (1.0 + c)) * k;
}
// v minus its component along n (removes round-off drift out of the tangent plane).
template <class T>
[[gnu::always_inline]] inline L3<T> tangent_part(const L3<T>& v, const L3<T>& n) {
  return v - lanes::dot(n, v) * n;
}
// Twist of a tangent vector by phi about n, as a Cayley transform: exactly norm-preserving and
// cheaper than sin/cos; it turns by 2 atan(phi/2) = phi + O(phi^3), phi being a per-step angle.
template <class T>
[[gnu::always_inline]] inline L3<T> twist_about(const L3<T>& v, const L3<T>& n, const T& phi) {
  const T t = 0.5 * phi, t2 = t * t;
  return ((1.0 - t2) * v + 2.0 * t * lanes::cross(n, v)) / (1.0 + t2);
}
inline Vec3 twist_about(const Vec3& v, const Vec3& n, double phi) {
  return to_vec3(twist_about(to_l3(v), to_l3(n), phi));
}

// Mindlin tangential stiffness without micro-slip, KT = (2-2nu)/(2-nu) KN, with a Coulomb cap.
struct MindlinTangential {
  double kt_over_kn = 0.0;
  double mu = 0.0;

  template <class T>
  [[gnu::always_inline]] T stiffness(const T& kn) const {
    return kt_over_kn * kn;
  }

  // Carries ft with the contact frame: the rotation taking n_old to n_new (carry_frame), then a
  // twist by `twist` radians about n_new (the mean spin of the pair). Both are exact rotations,
  // so a rigid motion of the pair leaves |ft| unchanged (objectivity). (update_contact uses
  // carry_frame and the Cayley twist_about; this exact-angle form is for callers and tests.)
  static Vec3 rotate(const Vec3& ft, const Vec3& n_old, const Vec3& n_new, double twist = 0.0) {
    Vec3 out = to_vec3(carry_frame(to_l3(ft), to_l3(n_old), to_l3(n_new)));
    if (twist != 0.0) {
      const double ct = std::cos(twist), st = std::sin(twist);
      out = ct * out + st * n_new.cross(out) + (1.0 - ct) * n_new.dot(out) * n_new;
    }
    return to_vec3(tangent_part(to_l3(out), to_l3(n_new)));
  }

  // One incremental step dFT = -KT duT with the energy-consistent rescaling when KT falls and
  // the projection onto the Coulomb circle |ft| <= mu fn, any lane type. Returns the lanes that
  // slide.
  template <class T>
  [[gnu::always_inline]] mask_t<T> update(L3<T>& ft, const L3<T>& dut, const T& kt_new, const T& kt_old,
                                          const T& fn) const {
    ft = lanes::select(kt_new < kt_old, (kt_new / kt_old) * ft, ft);
    ft = ft - kt_new * dut;
    const T limit = mu * fn;
    const T f2 = lanes::dot(ft, ft);
    const mask_t<T> sliding = f2 > limit * limit;
    ft = lanes::select(sliding, lanes::select(f2 > 0.0, limit / lanes::sqrt(f2), T{}) * ft, ft);
    return sliding;
  }
  bool update(Vec3& ft, const Vec3& dut, double kt_new, double kt_old, double fn) const {
    L3<double> f = to_l3(ft);
    const bool sliding = update(f, to_l3(dut), kt_new, kt_old, fn);
    ft = to_vec3(f);
    return sliding;
  }
};

struct HertzMindlin {
  HertzNormal normal;
  ViscousDamping damping;
  MindlinTangential tangential;

  static HertzMindlin from(const Material& m) {
    HertzMindlin law;
    law.normal.e_star = 0.5 * m.Et();
    law.damping.zeta = m.zeta;
    law.tangential.kt_over_kn = (2.0 - 2.0 * m.nu) / (2.0 - m.nu);
    law.tangential.mu = m.mu;
    return law;
  }
};

// R* = Ri Rj / (Ri + Rj).
template <class T>
[[gnu::always_inline]] inline T reduced_radius(const T& ri, const T& rj) {
  return ri * rj / (ri + rj);
}

// Geometry of a touching pair: shared by the MD loop and the static solver's rigidity matrix.
// The lever arms run from each centre to the contact point, so that a rigid rotation of the
// pair produces no relative displacement at the contact.
template <class T>
struct PairGeometryOf {
  L3<T> n;    // unit normal from i to j
  T dist;     // centre distance
  T h;        // deflection Ri + Rj - dist
  T lever_i;  // Ri - h/2
  T lever_j;  // Rj - h/2
};
template <class T>
[[gnu::always_inline]] inline PairGeometryOf<T> pair_geometry(const L3<T>& r_ij, const T& ri, const T& rj) {
  PairGeometryOf<T> g;
  g.dist = lanes::sqrt(lanes::dot(r_ij, r_ij));
  g.n = r_ij / g.dist;
  g.h = ri + rj - g.dist;
  g.lever_i = ri - 0.5 * g.h;
  g.lever_j = rj - 0.5 * g.h;
  return g;
}
// The scalar form, with R*.
struct PairGeometry {
  Vec3 n;          // unit normal from i to j
  double dist;     // centre distance
  double h;        // deflection Ri + Rj - dist
  double r_eff;    // Ri Rj / (Ri + Rj)
  double lever_i;  // Ri - h/2
  double lever_j;  // Rj - h/2
};
inline PairGeometry pair_geometry(const Vec3& r_ij, double ri, double rj) {
  const PairGeometryOf<double> l = pair_geometry(to_l3(r_ij), ri, rj);
  return {to_vec3(l.n), l.dist, l.h, reduced_radius(ri, rj), l.lever_i, l.lever_j};
}

// History a contact carries from one step to the next.
struct ContactHistory {
  Vec3 ft = Vec3::Zero();  // tangential force on j
  Vec3 n = Vec3::Zero();   // normal at the last update
  double kt = 0.0;         // tangential stiffness at the last update
  bool touching = false, sliding = false;
};

// The history a saved contact starts from, in the MD engine and in the static path alike: its
// tangential force and sliding flag as saved, the normal and tangential stiffness of the pair's
// current geometry, touching where it overlaps.
inline ContactHistory seeded_history(const PairGeometry& geo, const Vec3& ft, bool sliding, const HertzMindlin& law) {
  ContactHistory h;
  h.n = geo.n;
  h.ft = ft;
  h.kt = law.tangential.stiffness(law.normal.stiffness(geo.h, geo.r_eff));
  h.touching = geo.h > 0;
  h.sliding = sliding;
  return h;
}

// What one update of a pair produces.
struct ContactResponse {
  Vec3 f = Vec3::Zero();         // force on j (minus that on i)
  Vec3 torque_i = Vec3::Zero(), torque_j = Vec3::Zero();
  double h = 0.0, fn_el = 0.0, kn = 0.0;
  double fn_viscous = 0.0;       // f = (fn_el + fn_viscous) n + ft
};

// --- The contact update, written once for any lane type T ------------------------------------
// T = double: one pair (update_contact below wraps it for Vec3 callers); T = lanes::Pd: one pair
// per SIMD lane (the MD force loop, include/quasigran/md/contact_batch.hpp).
// Inputs of update_contact, lane-wise.
template <class T>
struct ContactInput {
  L3<T> r;         // x_j - x_i, shortest image
  T ri, rj;        // radii
  T r_eff;         // reduced_radius(ri, rj)
  L3<T> dv;        // v_j - v_i minus the affine field's difference
  L3<T> wi, wj;    // angular velocities
  T m_red;         // reduced mass
};
// ContactHistory, lane-wise (in and out); touching / sliding are masks.
template <class T>
struct ContactState {
  L3<T> ft, n;
  T kt;
  mask_t<T> touching, sliding;
};
// ContactResponse, lane-wise, with the torques as t = n x ft:
// torque_i = -(ri - h/2) t, torque_j = -(rj - h/2) t.
template <class T>
struct ContactOutput {
  L3<T> f, t;
  T h, fn_el, kn, fn_viscous;
};

// One step of the contact law, every lane a pair. Its branches are per-lane selections: an open
// lane (centres at least ri + rj apart) gets zero outputs and a forgotten (zero) history; a lane
// that was not touching starts with ft = 0. `friction` and the damping switch are the same for
// every lane and stay branches. When no lane is closed the result is returned at once: it is the
// one the selections give (a shortcut, not a different law).
template <class T>
[[gnu::always_inline]] inline ContactOutput<T> update_contact(const HertzMindlin& law, bool friction,
                                                              const ContactInput<T>& in, double dt,
                                                              ContactState<T>& hist) {
  using lanes::cross, lanes::dot, lanes::select;
  const T zero = T{};
  const L3<T> zero3 = lanes::zero3<T>();
  const T sum_r = in.ri + in.rj;
  const mask_t<T> closed = dot(in.r, in.r) < sum_r * sum_r;  // open lanes: history forgotten
  if (!lanes::any(closed)) {
    hist = ContactState<T>{zero3, zero3, zero, mask_t<T>{}, mask_t<T>{}};
    return ContactOutput<T>{zero3, zero3, zero, zero, zero, zero};
  }
  const PairGeometryOf<T> geo = pair_geometry(in.r, in.ri, in.rj);
  T fn_el, kn;
  law.normal.force_and_stiffness(geo.h, in.r_eff, fn_el, kn);
  // Velocity of j relative to i at the contact point.
  const L3<T> v_rel = in.dv - cross(geo.lever_i * in.wi + geo.lever_j * in.wj, geo.n);
  const T vn = dot(v_rel, geo.n);  // dh/dt = -vn
  T fn = fn_el;
  if (law.damping.zeta > 0) fn = lanes::max(zero, fn - law.damping.coefficient(kn, in.m_red) * vn);
  L3<T> f = fn * geo.n;
  L3<T> t = zero3;
  if (friction) {
    const T kt = law.tangential.stiffness(kn);
    // The previous ft carried to the new contact frame and twisted by the pair's mean spin; zero
    // for a new contact.
    const L3<T> carried = twist_about(tangent_part(carry_frame(hist.ft, hist.n, geo.n), geo.n), geo.n,
                                      0.5 * dt * dot(in.wi + in.wj, geo.n));
    L3<T> ft = select(hist.touching, carried, zero3);
    const T kt_old = select(hist.touching, hist.kt, kt);
    const mask_t<T> sliding =
        law.tangential.update(ft, lanes::splat<T>(dt) * (v_rel - vn * geo.n), kt, kt_old, fn_el);
    hist.ft = select(closed, ft, zero3);
    hist.kt = select(closed, kt, zero);
    hist.sliding = closed & sliding;
    f = f + ft;
    t = cross(geo.n, ft);
  } else {
    hist.ft = select(closed, hist.ft, zero3);
    hist.kt = select(closed, hist.kt, zero);
    hist.sliding = closed & hist.sliding;
  }
  hist.n = select(closed, geo.n, zero3);
  hist.touching = closed;
  ContactOutput<T> out;
  out.f = select(closed, f, zero3);
  out.t = select(closed, t, zero3);
  out.h = select(closed, geo.h, zero);
  out.fn_el = select(closed, fn_el, zero);
  out.kn = select(closed, kn, zero);
  out.fn_viscous = select(closed, fn - fn_el, zero);
  return out;
}

// One step of the contact law for a pair (the scalar instantiation): the MD engine runs the same
// template on SIMD lanes for every pair, the static solver's stiffness is its derivative.
// Inputs: branch vector r = x_j - x_i (shortest image), radii, dv = v_j - v_i minus the affine
// field's difference, angular velocities, the reduced mass (for damping) and the step dt over
// which the grains moved (0: forces of the history as it stands). `friction` = false skips the
// tangential law (mu = 0: no rotations needed). An open pair (|r| >= ri + rj) gives zero and
// forgets its history.
[[gnu::always_inline]] inline ContactResponse update_contact(const HertzMindlin& law, bool friction, const Vec3& r,
                                                             double ri, double rj, const Vec3& dv, const Vec3& wi,
                                                             const Vec3& wj, double m_red, double dt,
                                                             ContactHistory& hist) {
  const ContactInput<double> in{to_l3(r), ri, rj, reduced_radius(ri, rj), to_l3(dv), to_l3(wi), to_l3(wj), m_red};
  ContactState<double> st{to_l3(hist.ft), to_l3(hist.n), hist.kt, hist.touching, hist.sliding};
  const ContactOutput<double> o = update_contact(law, friction, in, dt, st);
  hist.ft = to_vec3(st.ft);
  hist.n = to_vec3(st.n);
  hist.kt = st.kt;
  hist.touching = st.touching;
  hist.sliding = st.sliding;
  ContactResponse out;
  out.f = to_vec3(o.f);
  if (friction && st.touching) {  // (an open pair's torques stay +0, as f's)
    const Vec3 t = to_vec3(o.t);
    out.torque_i = -(ri - 0.5 * o.h) * t;  // the lever arms of pair_geometry
    out.torque_j = -(rj - 0.5 * o.h) * t;
  }
  out.h = o.h;
  out.fn_el = o.fn_el;
  out.kn = o.kn;
  out.fn_viscous = o.fn_viscous;
  return out;
}

}  // namespace qg
