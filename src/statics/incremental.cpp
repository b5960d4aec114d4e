// GCC 12 with -march=native warns falsely (-Wmaybe-uninitialized, GCC bug 105593) inside its
// AVX-512 headers where Eigen reduces dynamic-size vectors; the pragma must precede the includes.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include "quasigran/statics/incremental.hpp"

#include "quasigran/analysis/packing.hpp"
#include "quasigran/core/contacts_from_geometry.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/md/triaxial.hpp"
#include "quasigran/statics/capacity.hpp"
#include "quasigran/statics/condensation.hpp"
#include "quasigran/statics/energy_step.hpp"
#include "quasigran/statics/moduli.hpp"
#include "quasigran/statics/stability.hpp"
#include "quasigran/statics/stiffness.hpp"
#include "quasigran/statics/tangent.hpp"

#include <Eigen/UmfPackSupport>
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <ostream>
#include <random>
#include <unordered_map>
#include <unordered_set>

namespace qg::statics {

const char* to_string(PathEnd e) {
  switch (e) {
    case PathEnd::ReachedQmax: return "reached q-max";
    case PathEnd::LimitLoad: return "limit load";
    case PathEnd::NetworkLost: return "network lost";
    case PathEnd::NoEquilibrium: return "no equilibrium";
    case PathEnd::Singular: return "singular tangent (mechanism)";
    case PathEnd::VerificationFailed: return "verification failed";
    case PathEnd::MaxIncrements: return "increment budget exhausted";
    case PathEnd::Stopped: return "stopped";
  }
  return "?";
}

PathEnd failed_crossing_end(double force, double torque, double stress, double q_peak, double verify_tol) {
  // Lateral stresses off by half of P once a load was carried: the network came apart (as MD
  // NCC's sample_lost), its limit load is the peak, whether the snap started from the peak itself
  // or from below it. Within the SPEC's equilibrium tolerance but not at rest by the crossing's
  // after the whole MD budget: the network creeps at fixed strain, the end of the fixed network's
  // quasistatic path. Otherwise the relaxation just did not settle.
  if (stress >= md::TriaxialSettings{}.lost_stress_error && q_peak > 0) return PathEnd::NetworkLost;
  if (force < verify_tol && torque < verify_tol && stress < verify_tol && q_peak > 0) return PathEnd::LimitLoad;
  return PathEnd::NoEquilibrium;
}

Status to_status(PathEnd e) {
  switch (e) {
    case PathEnd::ReachedQmax:
    case PathEnd::LimitLoad:
    case PathEnd::NetworkLost: return Status::Success;
    case PathEnd::NoEquilibrium: return Status::NotConverged;
    case PathEnd::Singular: return Status::NumericalIssue;
    case PathEnd::VerificationFailed: return Status::Rejected;
    case PathEnd::MaxIncrements: return Status::BudgetExhausted;
    case PathEnd::Stopped: return Status::Stopped;
  }
  return Status::InvalidInput;
}

ScaledResidual scaled_residual(const Eigen::VectorXd& R, const DofLayout& d, double a, double P, double volume) {
  const double fs = 1 / (a * a * P), ts = fs / a, ss = 1 / (volume * P);
  double worst = 0, sum = 0;
  for (int ag = 0; ag < d.active; ++ag) {
    const double f2 = R.segment<3>(d.translation(ag)).squaredNorm() * fs * fs;
    const double t2 = d.rotations ? R.segment<3>(d.rotation(ag)).squaredNorm() * ts * ts : 0.0;
    worst = std::max({worst, f2, t2});
    sum += f2 + t2;
  }
  // A stress row counts as if its error were spread over every active grain.
  const double weight = std::max(1, d.active);
  for (int k = 0; k < std::min(3, d.strains); ++k) {
    const double s2 = R[d.strain(k)] * R[d.strain(k)] * ss * ss;
    worst = std::max(worst, s2);
    sum += weight * s2;
  }
  return {std::sqrt(worst), std::sqrt(sum / std::max(1, d.grain_dofs()))};
}

namespace {

// The network and the contact histories at the last accepted increment.
struct Base {
  State state;                         // positions, cell, contact forces (for the checks)
  Network net;                         // frames, branch vectors, statuses at the last increment
  std::vector<ContactHistory> hist;    // update_contact's history per network contact
  int law_substeps = 1;                // PathSettings::law_substeps
};

// The contact law applied over one DOF increment from the base.
struct Trial {
  Eigen::VectorXd dq;
  Eigen::VectorXd R;                   // G^T f - f_ext (zero on a strain-controlled axis)
  std::vector<ContactHistory> hist;
  std::vector<ContactResponse> out;
  std::vector<Vec3> r;                 // new branch vectors
  double scaled = 0;                   // max scaled residual (the convergence test)
  double merit = 0;                    // weighted RMS scaled residual (descent test of the continuation)
  double volume = 0;
};

struct Loading {
  Vec3 sigma;                          // targets (axis 1 ignored under strain control)
  bool axis1_fixed = false;            // strain control: e_0 prescribed
  double e1 = 0;                       // the prescribed e_0
};

HertzMindlin static_law(const Material& m) {
  HertzMindlin law = HertzMindlin::from(m);
  law.damping.zeta = 0;  // no dynamics: elastic forces only
  return law;
}

// The first half of update_contact's tangential law over one step, written out again for what the
// law does not return: the force carried from the last state (rotated with the frame, twisted
// with the pair, rescaled when KT falls) and the elastic trial before the Coulomb projection.
// Kept in step with contact_law.hpp by the FD and path tests.
struct TangentialTrial {
  Vec3 carried = Vec3::Zero();  // ft before this step's increment
  Vec3 trial = Vec3::Zero();    // carried - KT du_t
  Vec3 dut = Vec3::Zero();      // tangential relative displacement of the step
};
TangentialTrial tangential_trial(const ContactHistory& before, const Vec3& r, double ri, double rj, const Vec3& dv,
                                 const Vec3& wi, const Vec3& wj, double kt_new) {
  TangentialTrial tt;
  const PairGeometry geo = pair_geometry(r, ri, rj);
  const Vec3 v_rel = dv - (geo.lever_i * wi + geo.lever_j * wj).cross(geo.n);
  tt.dut = v_rel - v_rel.dot(geo.n) * geo.n;
  if (before.touching) {
    tt.carried = twist_about(MindlinTangential::rotate(before.ft, before.n, geo.n, 0.0), geo.n,
                             0.5 * (wi + wj).dot(geo.n));
    if (kt_new < before.kt) tt.carried *= kt_new / before.kt;
  }
  tt.trial = tt.carried - kt_new * tt.dut;
  return tt;
}

Trial evaluate(const Base& b, const Eigen::VectorXd& dq, const Loading& load, double a, double P) {
  const Network& net = b.net;
  const DofLayout& d = net.dofs;
  const HertzMindlin law = static_law(net.material);
  const GrainDisplacements gd = to_grains(net, dq);
  const Mat3 E = gd.strain;
  Trial t;
  t.dq = dq;
  t.hist = b.hist;
  t.out.resize(net.contacts.size());
  t.r.resize(net.contacts.size());
  Eigen::VectorXd g = Eigen::VectorXd::Zero(d.size());
  Vec3 virial = Vec3::Zero();
  for (std::size_t k = 0; k < net.contacts.size(); ++k) {
    const NetworkContact& c = net.contacts[k];
    const Vec3 du = gd.u[c.j] - gd.u[c.i];
    t.r[k] = (Mat3::Identity() - E) * c.r + du;
    // The law over the increment in law_substeps equal steps along the straight DOF path (the
    // MD law integrates the tangential force step by step; one step evaluates KT at the end).
    const int m = b.law_substeps;
    for (int s = 1; s < m; ++s) {
      const double f = static_cast<double>(s) / m;
      update_contact(law, net.frictional, (Mat3::Identity() - f * E) * c.r + f * du, b.state.grains.r[c.i],
                     b.state.grains.r[c.j], (du - E * c.r) / m, gd.theta[c.i] / m, gd.theta[c.j] / m, 1.0, 1.0,
                     t.hist[k]);
    }
    const ContactResponse& o = t.out[k] =
        update_contact(law, net.frictional, t.r[k], b.state.grains.r[c.i], b.state.grains.r[c.j],
                       (du - E * c.r) / m, gd.theta[c.i] / m, gd.theta[c.j] / m, 1.0, 1.0, t.hist[k]);
    g.segment<3>(d.translation(c.aj)) += o.f;
    g.segment<3>(d.translation(c.ai)) -= o.f;
    if (d.rotations) {
      g.segment<3>(d.rotation(c.ai)) += o.torque_i;
      g.segment<3>(d.rotation(c.aj)) += o.torque_j;
    }
    virial += o.f.cwiseProduct(t.r[k]);
  }
  t.volume = net.volume;
  for (int k = 0; k < 3; ++k) t.volume *= 1 - dq[d.strain(k)];
  t.R = g;
  for (int k = 0; k < 3; ++k) t.R[d.strain(k)] = -virial[k] + t.volume * load.sigma[k];
  if (load.axis1_fixed) t.R[d.strain(0)] = 0;
  const ScaledResidual sr = scaled_residual(t.R, d, a, P, t.volume);
  t.scaled = sr.max;
  t.merit = sr.merit;
  return t;
}

// The network at the trial configuration: new frames, stiffnesses, forces and statuses.
Network trial_network(const Base& b, const Trial& t) {
  Network net = b.net;
  for (std::size_t k = 0; k < net.contacts.size(); ++k) {
    NetworkContact& c = net.contacts[k];
    const ContactHistory& h = t.hist[k];
    c.set_geometry(t.r[k], b.state.grains.r[c.i], b.state.grains.r[c.j]);
    c.kn = t.out[k].kn;
    c.kt = net.law.tangential.stiffness(c.kn);
    c.fn = t.out[k].fn_el;
    c.ft = h.ft;
    if (!h.touching)
      c.status = ContactStatus::Open;
    else if (!net.frictional)
      c.status = ContactStatus::Frictionless;
    else
      c.status = h.sliding ? ContactStatus::Sliding : ContactStatus::Sticking;
  }
  net.assign_rows();
  net.volume = t.volume;
  return net;
}

// The exact tangent block of one frictional contact when the law runs in sub-steps
// (Base::law_substeps > 1), where the closed form below (one step: KT at the end, the projection
// of one trial) does not hold: -d(the contact's share of R)/d q_c over contact_columns, by
// forward derivatives (lanes::Dual) through the same sub-steps as evaluate(). The grains and the
// strains move the contact only through w = u_j - u_i - E r (the branch vector is r + s w / m
// after sub-step s), so the derivatives are taken along w and the two rotations (9 directions)
// and spread over the columns: u_i -d/dw, u_j +d/dw, strain k -r_k d/dw_k. Rows as
// geometric_block's: u_i +df, u_j -df, theta_i -dT_i, theta_j -dT_j, strain k +d(f_k r_k).
using ContactDual = lanes::Dual<9>;  // w, theta_i, theta_j

// law: static_law's; the network has rotations and at most the three diagonal strains.
Eigen::MatrixXd substepped_block(const Base& b, const HertzMindlin& law, const NetworkContact& c,
                                 const ContactHistory& h0, const GrainDisplacements& gd) {
  using D = ContactDual;
  using lanes::L3;
  const DofLayout& d = b.net.dofs;
  auto seeded = [](const Vec3& v, int first) {
    return L3<D>{D::seed(v.x(), first), D::seed(v.y(), first + 1), D::seed(v.z(), first + 2)};
  };
  auto constant = [](const Vec3& v) { return L3<D>{D(v.x()), D(v.y()), D(v.z())}; };
  const L3<D> w = seeded(gd.u[c.j] - gd.u[c.i] - gd.strain * c.r, 0);
  const L3<D> r0 = constant(c.r);
  const int m = b.law_substeps;
  const double ri = b.state.grains.r[c.i], rj = b.state.grains.r[c.j];
  ContactInput<D> in{r0, D(ri), D(rj), D(reduced_radius(ri, rj)), w / D(m), seeded(gd.theta[c.i], 3) / D(m),
                     seeded(gd.theta[c.j], 6) / D(m), D(1.0)};
  ContactState<D> st{constant(h0.ft), constant(h0.n), D(h0.kt), h0.touching, h0.sliding};
  ContactOutput<D> o;
  for (int s = 1; s <= m; ++s) {
    in.r = r0 + D(static_cast<double>(s) / m) * w;
    o = update_contact(law, true, in, 1.0, st);
  }
  const D li = D(ri) - D(0.5) * o.h, lj = D(rj) - D(0.5) * o.h;  // torque_i = -li t, torque_j = -lj t
  const D rows[12] = {o.f.x,      o.f.y,      o.f.z,      li * o.t.x,     li * o.t.y,     li * o.t.z,
                      lj * o.t.x, lj * o.t.y, lj * o.t.z, o.f.x * in.r.x, o.f.y * in.r.y, o.f.z * in.r.z};
  // -dR over the columns: +df (u_i), -df (u_j), +d(l_i t) = -dT_i, +d(l_j t) = -dT_j, +d(f_k r_k).
  const int ncol = 12 + d.strains;
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(ncol, ncol);
  for (int x = 0; x < 9 + d.strains; ++x) {
    const int row = x < 3 ? x : x + 3;  // f on u_i's rows (u_j's below), the rest once
    for (int col = 0; col < 3; ++col) {
      const double dw = rows[x].d[col];
      K(row, col) = -dw;                                     // u_i
      K(row, 3 + col) = dw;                                  // u_j
      if (col < d.strains) K(row, 12 + col) = -c.r[col] * dw; // strain col (diagonal)
      K(row, 6 + col) = rows[x].d[3 + col];                  // theta_i
      K(row, 9 + col) = rows[x].d[6 + col];                  // theta_j
    }
    if (x < 3) K.row(3 + x) = -K.row(x);
  }
  return K;
}

// What the Newton matrix needs beyond the trial network, from the tangential trial force of each
// frictional contact (computed only when a tangent is assembled, not at every line-search trial):
// - a sliding contact's KT scaled by mu FN / |trial|: local_stiffness's sliding block KT (1 - s s)
//   is then the derivative of the projection;
// - dft_dh: the trial force carried - KT(h) du_t depends on h through KT = KT(h) (dKT/dh = KT / 2h
//   for Hertz-Mindlin) and, when KT fell, through the rescaling of the carried force by KT / KT_old
//   (projected for a sliding contact).
// With the law in sub-steps, the exact blocks come from substepped_block instead (the statuses
// and stiffnesses of the trial network still make the symmetric part for the preconditioner).
struct TangentInput {
  Network net;
  std::vector<Vec3> dft_dh;
  std::vector<Eigen::MatrixXd> exact_blocks;  // per contact with sub-steps (frictional), else empty
};
// closed_form: the one-step closed form whatever the sub-steps (check_increment_tangent's
// comparison: the tangent the sub-stepped law had until 2026-12-25).
TangentInput tangent_input(const Base& b, const Trial& t, bool closed_form = false) {
  TangentInput in{trial_network(b, t), std::vector<Vec3>(b.net.contacts.size(), Vec3::Zero()), {}};
  if (!b.net.frictional) return in;
  const GrainDisplacements gd = to_grains(b.net, t.dq);
  for (std::size_t k = 0; k < b.net.contacts.size(); ++k) {
    const NetworkContact& c0 = b.net.contacts[k];
    NetworkContact& c = in.net.contacts[k];
    const ContactResponse& o = t.out[k];
    if (!t.hist[k].touching || !(o.h > 0)) continue;
    const double kt = b.net.law.tangential.stiffness(o.kn);
    const TangentialTrial tt = tangential_trial(b.hist[k], t.r[k], b.state.grains.r[c0.i], b.state.grains.r[c0.j],
                                                gd.u[c0.j] - gd.u[c0.i] - gd.strain * c0.r, gd.theta[c0.i],
                                                gd.theta[c0.j], kt);
    const double ktp = kt / (2 * o.h);
    Vec3 dtrial = -ktp * tt.dut;
    if (b.hist[k].touching && kt < b.hist[k].kt) dtrial += (ktp / kt) * tt.carried;
    if (c.status == ContactStatus::Sliding) {
      // Consistent tangent of the projection: dft = mu dfn s + (mu FN / |trial|) (1 - s s) d trial.
      const double tn = tt.trial.norm();
      const double ratio = tn > 0 ? std::min(1.0, t.hist[k].ft.norm() / tn) : 1.0;
      const Vec3 s = tn > 0 ? Vec3(tt.trial / tn) : Vec3::Zero();
      c.kt *= ratio;
      dtrial = ratio * (dtrial - s * s.dot(dtrial));
    }
    in.dft_dh[k] = dtrial;
  }
  // The closed form above still gives the symmetric part (the preconditioner) and the stability
  // check's matrix; with sub-steps the exact blocks replace its exact part.
  if (b.law_substeps > 1 && !closed_form) {
    if (!b.net.dofs.rotations || b.net.dofs.strains > 3)
      throw Error("statics: the sub-stepped tangent needs rotations and diagonal strains");
    const HertzMindlin law = static_law(b.net.material);
    in.exact_blocks.resize(b.net.contacts.size());
    for (std::size_t k = 0; k < b.net.contacts.size(); ++k)
      if (in.net.contacts[k].status != ContactStatus::Open)
        in.exact_blocks[k] = substepped_block(b, law, b.net.contacts[k], b.hist[k], gd);
  }
  return in;
}

// The sticking contacts of a tangent's input within `margin` of their Coulomb cone set sliding
// along their tangential force, as a sliding contact's tangent has it (the slip direction s, no
// stiffness along s, dft_dh projected off s); returns how many.
int slide_near_cone(TangentInput& in, double margin) {
  int n = 0;
  const double mu = in.net.material.mu;
  for (std::size_t k = 0; k < in.net.contacts.size(); ++k) {
    NetworkContact& c = in.net.contacts[k];
    const double ftn = c.ft.norm();
    if (c.status != ContactStatus::Sticking || !(c.fn > 0) || ftn < (1 - margin) * mu * c.fn) continue;
    c.status = ContactStatus::Sliding;
    const Vec3 s = c.ft / ftn;
    in.dft_dh[k] -= s * s.dot(in.dft_dh[k]);
    ++n;
  }
  return n;
}

// What the Newton iterations keep across increments: the tangent's pattern and slots, and the
// preconditioner's symbolic analysis and last numeric factor (tangent.hpp).
struct Workspace {
  TangentAssembler assembler;
  TangentSolver solver;
  SparseMatrix exact, approx;
  std::pair<Eigen::VectorXd, Eigen::VectorXd> undamped;  // the last assembly's diagonals (redamp)
  int lu_solves = 0;
  int continuation_iterations = 0;
  double assembly_seconds = 0;
  double evaluate_seconds = 0;
  int evaluations = 0, newton_iterations = 0;
  Workspace(const Network& net, const Eigen::VectorXd& s, const PathSettings& set)
      : assembler(net),
        solver(assembler.pattern(), s, {.preconditioner = set.preconditioner}, net.dofs) {}
};

// evaluate(), timed and counted in the workspace (PathResult's profile).
Trial evaluate(const Base& b, const Eigen::VectorXd& dq, const Loading& load, double a, double P, Workspace& ws) {
  const auto t0 = std::chrono::steady_clock::now();
  Trial t = evaluate(b, dq, load, a, P);
  ws.evaluate_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ++ws.evaluations;
  return t;
}

// Rows of R in the Newton residual's units: force / a^2 P, torque / a^3 P, stress / P.
Eigen::VectorXd residual_scale(const Network& net, double a, double P) {
  const DofLayout& d = net.dofs;
  Eigen::VectorXd s(d.size());
  s.head(3 * d.active).setConstant(1.0 / (a * a * P));
  if (d.rotations) s.segment(3 * d.active, 3 * d.active).setConstant(1.0 / (a * a * a * P));
  s.tail(d.strains).setConstant(1.0 / (net.volume * P));
  return s;
}

struct NewtonOutcome {
  bool converged = false, singular = false;
  bool stopped = false;  // PathSettings::stop_requested was raised: the increment was abandoned
  int iterations = 0;
  Trial trial;
};

bool stop_raised(const PathSettings& set) { return set.stop_requested && *set.stop_requested; }

// Exact solve of the consistent tangent, for when GMRES fails even with a fresh factor (a tangent
// far from its symmetric part, near a mechanism): UMFPACK LU.
bool lu_solve(const SparseMatrix& exact, const Eigen::VectorXd& b, Eigen::VectorXd& x) {
  Eigen::UmfPackLU<SparseMatrix> lu;
  lu.compute(exact);
  if (lu.info() != Eigen::Success) return false;
  x = lu.solve(b);
  return x.allFinite();
}

// The step of one iteration: the consistent tangent at t (plus damping x its diagonal when
// damping > 0: pseudo-transient continuation) solved by GMRES, UMFPACK when that fails, then cut to
// the trust region. False when the matrix is singular. same_point: the last call assembled the
// tangent at t (a rejected continuation step): only the damping is changed.
bool tangent_step(const Base& b, const Trial& t, const Loading& load, const PathSettings& set, double a,
                  double damping, Workspace& ws, Eigen::VectorXd& step, LinearSolveInfo& li, bool same_point = false) {
  const DofLayout& d = b.net.dofs;
  const auto ta = std::chrono::steady_clock::now();
  const int fixed_strain = load.axis1_fixed ? 0 : -1;
  if (same_point) {
    ws.assembler.redamp(ws.undamped, damping, fixed_strain, ws.exact, ws.approx);
  } else {
    const TangentInput tangent = tangent_input(b, t);
    ws.assembler.assemble(tangent.net, tangent.dft_dh, load.sigma, set.regularization, fixed_strain, ws.exact,
                          ws.approx, damping, tangent.exact_blocks, &ws.undamped);
  }
  ws.assembly_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - ta).count();
  // Forcing term (inexact Newton): loose while the residual is large (the statuses still change,
  // an accurate solve of a tangent about to change is wasted), 1e-4 near the solution.
  // PathSettings::adaptive_forcing: near the end no more than the Newton tolerance needs, a
  // tenth of it after the step (looser than 1e-4 only below 1000 x tolerance, 1e-6, where the
  // statuses have settled; docs/log/2026-12-17-static-speed.md).
  double forcing = t.scaled > 1e-2 ? 1e-1 : (t.scaled > 1e-3 ? 1e-2 : 1e-4);
  if (set.adaptive_forcing && t.scaled <= 1e-3)
    forcing = std::max(forcing, std::min(1e-2, 0.1 * set.tolerance / std::max(t.scaled, 1e-300)));
  li = ws.solver.solve(ws.exact, ws.approx, t.R, step, forcing);
  if (!li.converged || !step.allFinite()) {
    ++ws.lu_solves;
    if (!lu_solve(ws.exact, t.R, step)) return false;
  }
  // Trust region: at most 1e-3 of strain and 1e-2 a of grain motion per iteration. Without it a
  // step from a near-singular tangent can land on the spurious root V -> 0 (every contact open,
  // the stress residual V sigma vanishing with the volume).
  double emax = 0, umax = 0;
  for (int k = 0; k < 3; ++k) emax = std::max(emax, std::abs(step[d.strain(k)]));
  for (int k = 0; k < 3 * d.active; ++k) umax = std::max(umax, std::abs(step[k]));
  const double scale = std::min({1.0, 1e-3 / std::max(emax, 1e-300), 1e-2 * a / std::max(umax, 1e-300)});
  step *= scale;
  return true;
}

// Pseudo-transient continuation (Kelley & Keyes 1998), for when Newton's line search finds no
// descent: (J + delta diag(J)) step = -R, full steps, delta following the residual (switched
// evolution relaxation: delta_k+1 = delta_k r_k+1 / r_k), so that it becomes Newton as the residual
// falls. Why it is needed: a grain whose rotation is held only by sliding contacts (no stiffness
// along the slip) and sticking contacts of vanishing FN has a near-zero tangent mode; Newton's step
// along it is long, crosses Coulomb kinks and the line search stalls at lambda ~ 1/4 (the linear
// model holds only in a tiny region). The damping bounds the motion along such modes per
// iteration, like an implicit overdamped dynamics, while the stiff part is solved as by Newton.
void continuation(const Base& b, const Loading& load, const PathSettings& set, double a, double P, Workspace& ws,
                  NewtonOutcome& res) {
  Trial& t = res.trial;
  double delta = set.continuation_damping;
  // Given up early (the increment is then halved) when the damping has to grow past
  // PathSettings::continuation_max_damping (no step, however short, lowers the residual: a kink
  // or no equilibrium nearby) or when 25 iterations did not halve the residual (a crawl that the
  // budget would not finish).
  std::vector<double> history{t.merit};  // the current point's merit at every iteration, rejected ones too
  Trial best = t;                         // lowest max residual seen (the convergence test's norm)
  bool rejected = false;                  // the last step was rejected: the tangent at t is assembled
  for (int it = 0; it < set.continuation_iterations && t.scaled >= set.tolerance && delta <= set.continuation_max_damping;
       ++it) {
    if (history.size() > 25 && t.merit > 0.5 * history[history.size() - 26]) break;
    if (stop_raised(set)) {
      res.stopped = true;
      return;
    }
    ++ws.continuation_iterations;
    Eigen::VectorXd step;
    LinearSolveInfo li;
    if (!tangent_step(b, t, load, set, a, delta, ws, step, li, rejected)) {
      res.singular = true;
      return;
    }
    Trial next = evaluate(b, t.dq + step, load, a, P, ws);
    ++res.iterations;
    if (next.scaled < best.scaled) best = next;
    rejected = !(next.merit < t.merit);
    if (rejected) {  // too long a step for the model: more damping, same point
      delta = std::max(4 * delta, 1e-6);
      history.push_back(t.merit);
      continue;
    }
    // Less damping after every success, faster than the residual falls when it falls slowly (a
    // long motion along a soft mode needs a small delta even though the residual hardly changes).
    // Stalled below the acceptable level, as in Newton: accepted (linear convergence at a kink).
    if (next.scaled < set.stall_tolerance && next.scaled > 0.5 * t.scaled) {
      t = std::move(next);
      break;
    }
    delta *= std::min(0.5, next.merit / t.merit);
    if (delta < 1e-8) delta = 0;
    t = std::move(next);
    history.push_back(t.merit);
  }
  if (t.scaled >= set.tolerance && best.scaled < t.scaled) t = std::move(best);
}

// with_continuation false: Newton alone, never the pseudo-transient continuation after it.
NewtonOutcome newton(const Base& b, const Loading& load, const PathSettings& set, double a, double P,
                     const Eigen::VectorXd& guess, Workspace& ws, bool with_continuation = true) {
  NewtonOutcome res;
  const DofLayout& d = b.net.dofs;
  Eigen::VectorXd dq = Eigen::VectorXd::Zero(d.size());
  if (load.axis1_fixed) dq[d.strain(0)] = load.e1;
  Trial t = evaluate(b, dq, load, a, P, ws);
  // Predictor: the previous increment, scaled to this one, when it starts closer than dq = 0.
  if (guess.size() == dq.size()) {
    Eigen::VectorXd g = guess;
    if (load.axis1_fixed) g[d.strain(0)] = load.e1;
    Trial tg = evaluate(b, g, load, a, P, ws);
    if (tg.scaled < t.scaled) t = std::move(tg);
  }
  // Inexact Newton: each step solves the consistent tangent by GMRES preconditioned with a CHOLMOD
  // factor of its symmetric part (possibly from an earlier iterate or increment: tangent.hpp),
  // UMFPACK when that fails.
  for (int it = 0; it < set.max_iterations; ++it) {
    if (t.scaled < set.tolerance) {
      res.converged = true;
      break;
    }
    if (stop_raised(set)) {
      res.stopped = true;
      break;
    }
    res.iterations = it + 1;
    ++ws.newton_iterations;
    Eigen::VectorXd step;
    LinearSolveInfo li;
    if (!tangent_step(b, t, load, set, a, 0.0, ws, step, li)) {
      res.singular = true;
      break;
    }
    // Backtracking: accept the first fraction that lowers the scaled residual.
    double lambda = 1;
    Trial next = evaluate(b, t.dq + step, load, a, P, ws);
    for (int ls = 0; ls < 6 && !(next.scaled < t.scaled); ++ls) {
      lambda *= 0.5;
      next = evaluate(b, t.dq + lambda * step, load, a, P, ws);
    }
    // Stalled below the acceptable level (linear convergence at a kink): accept.
    if (next.scaled < set.stall_tolerance && next.scaled > 0.5 * t.scaled) {
      t = std::move(next);
      break;
    }
    // No descent along an (inexact) Newton direction, or only a sliver of it: continuation.
    if (!(next.scaled < t.scaled) || (lambda < 0.1 && next.scaled > 0.9 * t.scaled)) {
      if (next.scaled < t.scaled) t = std::move(next);
      break;
    }
    t = std::move(next);
  }
  res.trial = std::move(t);
  // Newton stalled or ran out of iterations (slow descent at lambda ~ 1/8 is the same soft mode).
  if (with_continuation && !res.converged && !res.singular && !res.stopped && res.trial.scaled >= set.stall_tolerance &&
      set.continuation_iterations > 0) {
    continuation(b, load, set, a, P, ws, res);
    res.converged = res.trial.scaled < set.tolerance;
  }
  if (res.stopped) {
    res.converged = false;
    return res;
  }
  if (!res.converged && res.trial.scaled < set.stall_tolerance) res.converged = true;
  return res;
}

// Moves the base to the converged trial: positions, cell, contact histories and forces.
void accept(Base& b, const Trial& t) {
  const Network& net = b.net;
  const GrainDisplacements gd = to_grains(net, t.dq);
  const Mat3 F = Mat3::Identity() - gd.strain;
  State& s = b.state;
  for (std::size_t g = 0; g < s.grains.size(); ++g) s.grains.x[g] = F * s.grains.x[g] + gd.u[g];
  s.cell.L = F.diagonal().cwiseProduct(s.cell.L);
  for (auto& x : s.grains.x) x = s.cell.wrap(x);
  b.net = trial_network(b, t);
  b.hist = t.hist;
  for (std::size_t k = 0; k < net.contacts.size(); ++k) {
    Contact& c = s.contacts[net.contacts[k].state_index];
    c.h = t.out[k].h;
    c.fn = t.out[k].fn_el;
    c.ft = t.hist[k].touching ? t.hist[k].ft : Vec3::Zero();
    c.sliding = t.hist[k].sliding;
  }
  // The network's own branch vectors follow the same map (no re-imaging: the network is fixed).
}

// The base moved to a relaxed configuration of the same network (relax_across): positions, cell,
// the network contacts' geometry, forces, statuses and histories, as the MD engine left them (a
// contact it does not list touches no more: open, no force). Other contacts (those of rattlers)
// are left as they were, as accept() leaves them.
void rebase(Base& b, const State& relaxed) {
  State& s = b.state;
  s.grains.x = relaxed.grains.x;
  s.cell = relaxed.cell;
  const auto key = [n = static_cast<long long>(s.grains.size())](int i, int j) {
    return static_cast<long long>(i) * n + j;
  };
  std::unordered_map<long long, const Contact*> touching;
  for (const Contact& c : relaxed.contacts) touching.emplace(key(c.i, c.j), &c);
  Network& net = b.net;
  for (std::size_t k = 0; k < net.contacts.size(); ++k) {
    NetworkContact& c = net.contacts[k];
    Contact& sc = s.contacts[c.state_index];
    c.set_geometry(s.cell.min_image(s.grains.x[c.j] - s.grains.x[c.i]), s.grains.r[c.i], s.grains.r[c.j]);
    const auto it = touching.find(key(sc.i, sc.j));
    const bool touches = it != touching.end() && c.h > 0;
    sc.h = c.h;
    sc.fn = touches ? it->second->fn : 0.0;
    sc.ft = touches && net.frictional ? it->second->ft : Vec3::Zero();
    sc.sliding = touches && it->second->sliding;
    c.kn = net.law.normal.stiffness(c.h, c.r_eff);
    c.kt = net.law.tangential.stiffness(c.kn);
    c.fn = sc.fn;
    c.ft = sc.ft;
    c.status = !touches ? ContactStatus::Open
               : !net.frictional ? ContactStatus::Frictionless
               : sc.sliding ? ContactStatus::Sliding : ContactStatus::Sticking;
    ContactHistory& h = b.hist[k];
    h.n = c.n;
    h.ft = c.ft;
    h.kt = c.kt;
    h.touching = touches;
    h.sliding = sc.sliding;
  }
  net.assign_rows();
  net.volume = s.cell.volume();
}

// A crossing's first relaxation stops at this force and torque (a^2 P, a^3 P): half the SPEC's
// tolerance; its retries (cross_by_relaxation) go tighter.
constexpr double kRelaxForceTol = 0.5e-4;

struct Relaxation {
  bool converged = false;
  bool stopped = false;       // PathSettings::stop_requested raised during MD: the base did not move
  // Not converged to its tolerance, but at rest by the first try's (a tighter try ran out of MD
  // steps on a creeping soft mode): the base moved there, and Newton may still finish it.
  bool usable = false;
  long steps = 0;             // MD steps, or Ipopt iterations (SnapCrossing::EnergyMinimization)
  double seconds = 0;
  md::EquilibriumReport report;
};

// The last accepted state with the axial strain increment e1 applied affinely, every network
// contact loaded by the contact law over that motion (evaluate: Hertz at the new h, the
// tangential spring by -KT du_t, the Coulomb projection). Moving the positions alone would load
// only the normal springs: the MD engine's tangential law is incremental, so a jump of the
// positions lets every contact slide freely over it, and the relaxation then landed below the
// quasistatic path (docs/static-solver.md, "Robustness").
State affinely_loaded(const Base& b, double e1, double a, double P) {
  if (e1 == 0) return b.state;
  Eigen::VectorXd dq = Eigen::VectorXd::Zero(b.net.dofs.size());
  dq[b.net.dofs.strain(0)] = e1;
  Base moved = b;
  accept(moved, evaluate(b, dq, Loading{}, a, P));
  return moved.state;
}

// Crosses a local instability as MD NCC does (PathSettings::relax_steps): MD on the network's own
// contacts (no contact creation; rattlers, outside the network, feel nothing) applies the axial
// strain increment e1 through the strain rate (relax_inertia > 0; else at once, affinely_loaded),
// then relaxes at fixed axial strain, the lateral stresses held at P, until every grain is in
// equilibrium. The base follows where the state is usable.
Relaxation relax_across(Base& b, double e1, double P, double a, const PathSettings& set, double force_tol) {
  const auto t0 = std::chrono::steady_clock::now();
  const bool gradual = set.relax_inertia > 0;
  State s = gradual ? b.state : affinely_loaded(b, e1, a, P);
  for (auto& v : s.grains.v) v.setZero();
  for (auto& w : s.grains.w) w.setZero();
  const std::vector<Contact> loaded = std::move(s.contacts);
  s.contacts.clear();
  for (const NetworkContact& c : b.net.contacts) s.contacts.push_back(loaded[c.state_index]);
  s.material.zeta = std::max(s.material.zeta, set.relax_zeta);
  md::Settings ms;
  ms.ncc = true;
  const md::RelaxResult r = md::relax_at_fixed_axial_strain(s, P, set.relax_steps, ms, force_tol,
                                                            gradual ? e1 : 0.0, set.relax_inertia, set.stop_requested);
  Relaxation out;
  out.converged = r.info.ok();
  out.stopped = r.info.status == Status::Stopped;
  out.steps = r.info.iterations;
  out.report = r.report;
  out.usable = out.converged || (!out.stopped && r.report.force < kRelaxForceTol && r.report.torque < kRelaxForceTol &&
                                 r.report.stress < r.report.stress_tol);
  if (out.usable) rebase(b, r.state);

  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

// Crosses a local instability by minimizing the network's incremental energy with Ipopt
// (energy_step.hpp): the axial strain increment e1 applied affinely, the grains, their rotations
// and the lateral strains at the minimizer, the tangential forces carried from the base's
// histories. The base follows on success.
Relaxation minimize_across(Base& b, double e1, double P, double a) {
  std::vector<Vec3> ft, n;
  std::vector<double> kt;
  for (const ContactHistory& h : b.hist) {
    ft.push_back(h.touching ? h.ft : Vec3::Zero());
    n.push_back(h.n);
    kt.push_back(h.kt);
  }
  const EnergyStepResult r = minimize_increment(b.state, b.net, ft, n, kt, e1, P, a);
  Relaxation out;
  out.converged = out.usable = r.info.ok();
  out.steps = std::max(1L, static_cast<long>(r.info.iterations));
  out.seconds = r.info.seconds;
  if (out.converged) rebase(b, r.state);
  return out;
}

// One crossing: by the energy minimizer where asked, MD relaxation where it fails or otherwise.
Relaxation cross_once(Base& b, double e1, double P, double a, const PathSettings& set, double force_tol,
                      PathResult& out) {
  if (set.crossing == SnapCrossing::EnergyMinimization) {
    const Relaxation r = minimize_across(b, e1, P, a);
    out.energy_seconds += r.seconds;
    if (r.converged) {
      ++out.energy_crossings;
      out.energy_iterations += r.steps;
      return r;
    }
    ++out.energy_failures;
  }
  return relax_across(b, e1, P, a, set, force_tol);
}

// The network of a state and its contact histories, seeded as the MD engine seeds them from a
// state (qg::seeded_history): the path's start, and its restart on a smaller network (below).
Base make_base(const State& s, int law_substeps) {
  Base b;
  b.state = s;
  b.law_substeps = law_substeps;
  NetworkSettings ns;
  ns.strains = StrainDofs::Diagonal;
  ns.all_sticking = false;
  b.net = extract_network(s, ns);
  b.hist.resize(b.net.contacts.size());
  for (std::size_t k = 0; k < b.net.contacts.size(); ++k) {
    const NetworkContact& c = b.net.contacts[k];
    const PairGeometry geo{c.n, c.dist, c.h, c.r_eff, c.lever_i, c.lever_j};
    b.hist[k] = seeded_history(geo, c.ft, s.contacts[c.state_index].sliding, b.net.law);
  }
  return b;
}

// Grains of the network that carry no load any more (qg::coordination on the current forces:
// fewer than two force-carrying contacts, propagated). Left in, each is a zero or near-zero mode
// of the tangent (held only by the regularization) along which Newton's steps run off.
int new_rattlers(const Base& b) {
  const Coordination z = coordination(b.state);
  int n = 0;
  for (std::size_t g = 0; g < z.is_rattler.size(); ++g) n += z.is_rattler[g] && b.net.active_of_grain[g] >= 0;
  return n;
}

struct Crossing {
  bool md_failed = false;
  bool stopped = false;  // PathSettings::stop_requested raised: the crossing was abandoned
  long steps = 0;
  md::EquilibriumReport report;  // where MD stopped, when it failed
  NewtonOutcome nw;
};

// An increment across a snap-through (PathSettings::relax_steps): the strain e1 crossed by MD
// relaxation (relax_across), then Newton at zero further strain from the relaxed state. Where
// Newton cannot finish from there, MD goes on (below). The base moves to the relaxed state only
// when the crossing succeeds: else it stays the last accepted increment's.
Crossing cross_by_relaxation(Base& base, double e1, Loading l, const PathSettings& set, double a, double P,
                             Workspace& ws, PathResult& out) {
  Crossing c;
  Base b = base;
  l.e1 = 0;
  ++out.relaxations;
  // Attempts: the strain crossed, then the same state relaxed further (a tenth of the force
  // tolerance), then the strain crossed again (the snap not finished), relaxed further again.
  const double strains[4] = {e1, 0, e1, 0};
  const double tolerances[4] = {kRelaxForceTol, kRelaxForceTol / 10, kRelaxForceTol / 10, kRelaxForceTol / 100};
  for (int attempt = 0; attempt < 4; ++attempt) {
    const Relaxation rx = cross_once(b, strains[attempt], P, a, set, tolerances[attempt], out);
    out.relax_md_steps += rx.steps;
    out.relax_seconds += rx.seconds;
    c.steps += rx.steps;
    if (rx.stopped) {
      c.stopped = true;
      return c;
    }
    if (!rx.usable || (attempt == 0 && !rx.converged)) {
      c.md_failed = true;
      c.report = rx.report;
      return c;
    }
    c.nw = newton(b, l, set, a, P, Eigen::VectorXd(), ws);
    if (c.nw.stopped) {
      c.stopped = true;
      return c;
    }
    if (c.nw.converged || !rx.converged) break;  // MD can relax no further within its budget
  }
  // A relaxed state Newton could not finish (a soft mode still creeping) but in equilibrium by
  // the SPEC's criteria with a margin: accepted there, and verified like any other increment.
  if (!c.nw.converged && c.nw.trial.scaled < 0.5 * set.verify_tol) {
    c.nw.converged = true;
    ++out.accepted_at_spec_tolerance;
  }
  if (c.nw.converged) base = std::move(b);
  return c;
}

}  // namespace

State with_touching_contacts(State s) {
  std::erase_if(s.contacts, [](const Contact& c) { return !(c.h > 0); });
  return s;
}

void judge_failure(FailureCertificate& f, double q_failed, bool limit_load) {
  constexpr double kTol = 1e-3;
  f.at_capacity = q_failed >= f.upper_bound - kTol;
  if (f.at_capacity) {
    f.verdict = "at the rigid capacity of the network: the end of regime I";
  } else if (!(q_failed < f.q_over_P - kTol)) {
    // Between the certified bounds (or no number): neither at the capacity nor below it is proved.
    f.verdict = "within the certified bounds of the rigid capacity (" + std::to_string(f.q_over_P) + " to " +
                (std::isfinite(f.upper_bound) ? std::to_string(f.upper_bound) : std::string("no upper bound")) +
                "): whether the path stopped at the capacity or below it is not decided";
  } else if (limit_load) {
    // Coulomb friction is not associated (sliding without normal separation): the limit load of the
    // elastic-frictional network need not reach the largest statically admissible load.
    f.verdict = "below the rigid capacity: the limit load of the elastic-frictional network (the peak of its "
                "strain-controlled path) is lower than the largest admissible load";
  } else {
    f.verdict = "below the rigid capacity: an admissible force state exists there; the elastic network (or the "
                "Newton solver) failed first";
  }
}

namespace {

// E_m of the network's touching contacts (ModuliSolver, normal strains); NaN when it fails.
double network_young_modulus(const State& s) {
  ModuliSettings ms;
  ms.strains = StrainDofs::Diagonal;
  ModuliSolver m(ms);
  m.compute(with_touching_contacts(s));
  return m.info().ok() && m.result().exact.defined ? m.result().exact.E_m : std::numeric_limits<double>::quiet_NaN();
}

TurningPoint turning_point(const State& s, const std::vector<IncrementRecord>& records) {
  TurningPoint tp;
  tp.record = records.size() - 1;
  tp.q_over_P = records.back().q_over_P;
  tp.eps_a = records.back().eps_a;
  tp.E_m = network_young_modulus(s);
  return tp;
}

// Overlapping pairs that are not contacts of the network (IncrementRecord::n_new_contacts).
void count_new_contacts(const Base& b, IncrementRecord& rec) {
  const State& s = b.state;
  const auto key = [n = static_cast<long long>(s.grains.size())](int i, int j) {
    return static_cast<long long>(std::min(i, j)) * n + std::max(i, j);
  };
  std::unordered_set<long long> network;
  network.reserve(2 * s.contacts.size());
  for (const Contact& c : s.contacts) network.insert(key(c.i, c.j));
  for_each_overlapping_pair(s.cell, s.grains.x, s.grains.r, [&](int i, int j, const Vec3& d) {
    const double ri = s.grains.r[i], rj = s.grains.r[j], h = ri + rj - d.norm();
    if (h <= 0 || network.count(key(i, j))) return;
    ++rec.n_new_contacts;
    rec.max_new_overlap = std::max(rec.max_new_overlap, h / std::min(ri, rj));
  });
}

// The independent checks on the updated state (analysis/packing.hpp, not the solver's sums).
IncrementRecord verify(const Base& before, const Base& b, const Trial& t, const Loading& load, double P,
                       const Vec3& L0, double V0) {
  IncrementRecord rec;
  const State& s = b.state;
  const Residuals res = residuals(s, P);
  rec.max_force = res.max_force;
  rec.max_torque = res.max_torque;
  const Mat3 sigma = contact_stress(s);
  for (int k = 0; k < 3; ++k) {
    rec.sigma[k] = sigma(k, k);
    if (!(k == 0 && load.axis1_fixed)) rec.stress_error = std::max(rec.stress_error, std::abs(sigma(k, k) - load.sigma[k]) / P);
  }
  rec.residual = std::max({rec.max_force, rec.max_torque, rec.stress_error});
  rec.eps_a = (L0[0] - s.cell.L[0]) / L0[0];
  rec.eps_v = (V0 - s.cell.volume()) / V0;
  rec.q_over_P = (sigma(0, 0) - 0.5 * (sigma(1, 1) + sigma(2, 2))) / P;
  // Coulomb and the sign of the dissipation, from the stored forces and the DOF increment.
  const double mu = s.material.mu;
  double mean_fn = 0;
  for (const auto& c : b.net.contacts) mean_fn += c.fn;
  mean_fn = std::max(mean_fn / static_cast<double>(std::max<std::size_t>(1, b.net.contacts.size())), 1e-300);
  rec.coulomb_excess = -1;
  rec.min_slip_work = 0;
  const double a = before.net.mean_diameter;
  const GrainDisplacements gd = to_grains(before.net, t.dq);
  for (std::size_t k = 0; k < b.net.contacts.size(); ++k) {
    const NetworkContact& c = b.net.contacts[k];
    const Contact& sc = s.contacts[c.state_index];
    if (c.status == ContactStatus::Open) ++rec.n_open;
    if (sc.fn < 0) rec.coulomb_excess = std::max(rec.coulomb_excess, -sc.fn / mean_fn);
    if (mu > 0) rec.coulomb_excess = std::max(rec.coulomb_excess, (sc.ft.norm() - mu * sc.fn) / (mu * mean_fn));
    if (c.status != ContactStatus::Sliding) continue;
    ++rec.n_sliding;
    // Plastic slip = tangential displacement minus its elastic part (ft_new - ft_carried) / -KT;
    // the dissipation -ft_new . slip must be >= 0.
    const NetworkContact& c0 = before.net.contacts[k];
    const Vec3 du = gd.u[c.j] - gd.u[c.i];
    const double kt = before.net.law.tangential.stiffness(t.out[k].kn);
    const TangentialTrial tt = tangential_trial(before.hist[k], t.r[k], s.grains.r[c.i], s.grains.r[c.j],
                                                du - gd.strain * c0.r, gd.theta[c.i], gd.theta[c.j], kt);
    const Vec3 slip = tt.dut + (sc.ft - tt.carried) / kt;
    rec.min_slip_work = std::min(rec.min_slip_work, -sc.ft.dot(slip) / (mean_fn * a));
  }
  count_new_contacts(b, rec);
  return rec;
}

FailureCertificate certify_failure(const State& last, double P, double q_failed, bool limit_load) {
  FailureCertificate f;
  CapacitySettings cs;
  cs.pressure = P;
  RigidCapacity cap(cs);
  const CapacityResult& c = cap.solve(extract_network(last));
  f.checked = true;
  f.status = capacity_status(c.info.status);
  f.q_over_P = c.q_over_p;
  f.upper_bound = c.upper_bound;
  if (!c.info.ok()) {
    f.verdict = "capacity not certified: " + c.info.message;
    return f;
  }
  judge_failure(f, q_failed, limit_load);
  return f;
}

// The linear algebra counts of a workspace, added to the path's totals.
void add_counts(const Workspace& ws, PathResult& out) {
  out.factorizations += ws.solver.factorizations();
  out.gmres_iterations += ws.solver.gmres_iterations();
  out.lu_solves += ws.lu_solves;
  out.continuation_iterations += ws.continuation_iterations;
  out.factor_seconds += ws.solver.factor_seconds();
  out.gmres_seconds += ws.solver.gmres_seconds();
  out.assembly_seconds += ws.assembly_seconds;
  out.precondition_seconds += ws.solver.precondition_seconds();
  out.evaluate_seconds += ws.evaluate_seconds;
  out.evaluations += ws.evaluations;
  out.newton_iterations += ws.newton_iterations;
  out.preconditioner = ws.solver.preconditioner();
  out.factor_nonzeros = ws.solver.analysis().factor_nonzeros;
}

// The size of the axial strain increment expected to change sigma_1 by `gain` (Pa), from the
// secant slope of the last two accepted increments, within 1e-3 to 100 times the last
// increment's strain; the last increment's strain again where the secant is flat or of the
// wrong sign (near a peak it would ask for an unbounded or negative step: the same strain
// crosses a flat part of the curve). Smaller steps only where the goal (a turning point, q = 0
// at the end of an unloading, q-max) is near: a floor at the last strain overshot q = 0 by 0.7
// of a load step on mu03-250.
double takeover_strain(const std::vector<IncrementRecord>& rec, double gain) {
  const IncrementRecord& x = rec[rec.size() - 1];
  const IncrementRecord& y = rec[rec.size() - 2];
  const double de = x.eps_a - y.eps_a, ds = x.sigma[0] - y.sigma[0];
  const double last = std::max(std::abs(de), 1e-12);
  if (!(ds * de > 0)) return last;
  return std::clamp(gain * de / ds, 1e-3 * last, 100 * last);
}

// The increment solver: the network at the last accepted increment (Base), the workspace its
// Newton iterations keep, and the scales of the residual (a: mean diameter, P: the lateral
// stress). It solves one increment for a given loading (Newton, then continuation), restarts on
// a smaller network when grains stop carrying load (renetwork), crosses a snap-through by MD
// relaxation, and moves the base to an accepted increment.
class IncrementSolver {
 public:
  IncrementSolver(const State& initial, double P, const PathSettings& set, PathResult& out)
      : set_(set), b_(make_base(initial, set.law_substeps)), a_(b_.net.mean_diameter), P_(P) {
    out.active_grains = b_.net.dofs.active;
    out.contacts = static_cast<int>(b_.net.contacts.size());
    const auto ts = std::chrono::steady_clock::now();
    ws_.emplace(b_.net, residual_scale(b_.net, a_, P_), set_);
    out.setup_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - ts).count();
  }

  const Base& base() const { return b_; }

  // The residual at the base itself (no increment): the check of the initial state.
  Trial at_base(const Loading& load) const {
    return evaluate(b_, Eigen::VectorXd::Zero(b_.net.dofs.size()), load, a_, P_);
  }

  // continuation false: Newton alone (the try of an increment right after a snap, PathRunner::increment).
  NewtonOutcome solve(const Loading& l, const Eigen::VectorXd& guess, bool continuation = true) {
    return newton(b_, l, set_, a_, P_, guess, *ws_, continuation);
  }

  int rattlers() const { return new_rattlers(b_); }

  // Grains that carry nothing any more leave the network (their soft modes stop Newton): the
  // base and the workspace re-made on the smaller network.
  void renetwork(PathResult& out) {
    out.removed_grains += new_rattlers(b_);
    ++out.renetworks;
    add_counts(*ws_, out);
    b_ = make_base(b_.state, set_.law_substeps);
    ws_.emplace(b_.net, residual_scale(b_.net, a_, P_), set_);
    gmres_before_ = factors_before_ = 0;
  }

  Crossing cross(double e1, const Loading& l, PathResult& out) {
    return cross_by_relaxation(b_, e1, l, set_, a_, P_, *ws_, out);
  }

  // Moves the base to the converged trial; returns the base it left (for the verification).
  Base accept_increment(const Trial& t) {
    Base before = b_;
    accept(b_, t);
    return before;
  }

  // The linear algebra of the increment just accepted (halved tries included).
  void count_increment(IncrementRecord& rec) {
    rec.gmres_iterations = ws_->solver.gmres_iterations() - gmres_before_;
    rec.factorizations = ws_->solver.factorizations() - factors_before_;
    gmres_before_ = ws_->solver.gmres_iterations();
    factors_before_ = ws_->solver.factorizations();
  }

  void add_totals(PathResult& out) const { add_counts(*ws_, out); }

  // PathSettings::stability at the trial t just accepted from `before`: the consistent tangent
  // Newton converged with, its axial strain held (as MD NCC holds it), in matrices of its own.
  void stability(const Base& before, const Trial& t, const Loading& l, IncrementRecord& rec) const {
    TangentInput tangent = tangent_input(before, t);
    SparseMatrix exact, approx;
    ws_->assembler.assemble(tangent.net, tangent.dft_dh, l.sigma, set_.regularization, 0, exact, approx);
    const TangentStability ts = tangent_stability(exact);
    rec.det_sign = ts.det_sign;
    rec.negative_modes = ts.negative_modes;
    rec.near_cone = slide_near_cone(tangent, set_.stability_cone_margin);
    ws_->assembler.assemble(tangent.net, tangent.dft_dh, l.sigma, set_.regularization, 0, exact, approx);
    rec.det_sign_near_cone = determinant_sign(exact);
  }

 private:
  const PathSettings& set_;
  Base b_;
  double a_, P_;
  std::optional<Workspace> ws_;  // re-made in place when the network loses grains (renetwork)
  int gmres_before_ = 0, factors_before_ = 0;
};

// The loading of the next increment.
struct Target {
  Loading load;
  double q = 0;             // q/P aimed at (stress control; the current q/P otherwise)
  bool final_step = false;  // stress control: this increment reaches q-max
};

// What one try of an increment led to.
enum class Outcome { Accepted, Retry, End };

// Path control: the loop over increments, under stress control, strain control, or the strain
// increments that take stress control over (PathSettings::strain_takeover); the halving of a
// failed increment, the turning points, and the ends (q-max, the limit load, failures).
class PathRunner {
 public:
  PathRunner(const State& initial, const PathSettings& set) : set_(set), t0_(std::chrono::steady_clock::now()) {
    const double mean = require_equilibrium(initial);
    const Mat3 sigma0 = contact_stress(initial);
    // The lateral stresses held, the state's own; P (SPEC §3: sigma_2 = sigma_3 = P, q = sigma_1 - P)
    // is their mean, also for a state that starts deviatoric (one written mid-path). A network with
    // no lateral stress at all (a chain along axis 1) keeps the mean stress as its scale.
    lateral_ = 0.5 * (sigma0(1, 1) + sigma0(2, 2));
    P_ = lateral_ > 1e-6 * mean ? lateral_ : mean;
    out_.pressure = P_;
    solver_.emplace(initial, P_, set_, out_);
    L0_ = initial.cell.L;
    V0_ = initial.cell.volume();
    load_.sigma = Vec3(sigma0(0, 0), lateral_, lateral_);
    {
      const Trial t = solver_->at_base(load_);
      IncrementRecord rec = verify(solver_->base(), solver_->base(), t, load_, P_, L0_, V0_);
      if (set_.stability) solver_->stability(solver_->base(), t, load_, rec);
      out_.records.push_back(rec);
    }
    turns_ = set_.unload_at;
    q_ = (sigma0(0, 0) - lateral_) / P_;
    strain_control_ = set_.control == PathControl::Strain;
    step_ = strain_control_ ? set_.deps : set_.dq;
    nominal_ = step_;
    out_.q_peak = q_;
    q_rise_ = q_;
    last_step_ = step_;
    last_report_ = t0_;
  }

  PathResult run(std::clock_t c0) {
    out_.end = PathEnd::MaxIncrements;
    for (int inc = 0; inc < set_.max_increments; ++inc) {
      if (stop_raised(set_)) {
        stopped();
        break;
      }
      const Outcome o = increment();
      if (o == Outcome::Retry) --inc;  // the same increment again (halved, renetworked, taken over)
      if (o == Outcome::End) break;
    }
    return finish(c0);
  }

 private:
  bool by_strain() const { return strain_control_ || takeover_; }

  Target next_target() const;
  Eigen::VectorXd predictor(const Loading& l) const;
  Outcome increment();
  bool cross_snap(Loading& l, NewtonOutcome& nw, long& relax_md_steps);
  Outcome advance(const Target& tg, const Loading& l, long relax_md_steps);
  bool takes_over(const NewtonOutcome& nw) const;
  Outcome failed(const NewtonOutcome& nw, const Loading& l, const Target& tg, long relax_md_steps);
  bool record(const NewtonOutcome& nw, const Loading& l, long relax_md_steps);
  bool limit_reached(double q_before, long relax_md_steps);
  void turn();
  void report_progress();
  // The end on a stop request, polled between increments and inside them (Newton, continuation,
  // MD relaxations): the increment under way is abandoned, the path ends at the last accepted one.
  Outcome stopped() {
    out_.end = PathEnd::Stopped;
    out_.info.message = "stop requested";
    return Outcome::End;
  }
  PathResult finish(std::clock_t c0);

  const PathSettings& set_;
  const std::chrono::steady_clock::time_point t0_;
  PathResult out_;
  double lateral_ = 0, P_ = 0;
  std::optional<IncrementSolver> solver_;
  Vec3 L0_;
  double V0_ = 0;
  Loading load_;            // the loading of the last accepted increment
  std::vector<double> turns_;
  std::size_t next_turn_ = 0;
  int direction_ = 1;
  double q_ = 0;            // current q/P
  bool strain_control_ = false;
  double step_ = 0, nominal_ = 0;
  int halvings_ = 0;
  Eigen::VectorXd last_dq_;
  bool takeover_ = false;   // stress control continued by strain increments (PathSettings::strain_takeover)
  int flat_steps_ = 0;      // consecutive takeover steps that did not raise q/P
  double last_e1_ = 0;      // prescribed strain of the last accepted takeover increment (its predictor)
  double eps_at_peak_ = 0;  // eps_a where q/P last rose by more than limit_q_tolerance
  double q_rise_ = 0;       // q/P there
  bool last_relaxed_ = false;  // the last accepted increment crossed a snap by MD relaxation
  // E_m of the initial state, for a takeover at the very first increment (no secant slope yet):
  // set by failed() when it takes over there; NaN when the moduli solver failed.
  double initial_E_m_ = 0;
  double last_smooth_e1_ = 0;  // |strain| of the last strain increment accepted without a relaxation
  double last_step_ = 0;
  int last_direction_ = 1;
  std::chrono::steady_clock::time_point last_report_;
};

Target PathRunner::next_target() const {
  Target tg;
  tg.load = load_;
  tg.q = q_;
  Loading& l = tg.load;
  if (strain_control_) {
    l.axis1_fixed = true;
    l.e1 = direction_ * step_;
  } else if (takeover_) {
    // Axial strain sized to the load step by the last secant slope (at least the last increment's
    // strain, so that a flat part of the curve is crossed), halved like a load step on failure.
    // Unloading (after a turning point reached this way) goes on by strain decrements, the first
    // sized by E_m at the turn: where stress increments fail on loading, they fail on unloading
    // too (docs/static-solver.md, "Turning points under strain increments").
    l.axis1_fixed = true;
    const double goal =
        direction_ < 0 ? 0.0 : next_turn_ < turns_.size() ? std::min(turns_[next_turn_], set_.q_max) : set_.q_max;
    const double gain = std::min(nominal_, std::max(direction_ * (goal - q_), 1e-3 * nominal_)) * P_;
    const bool just_turned = !out_.turns.empty() && out_.turns.back().record == out_.records.size() - 1;
    double size = 0;
    if (just_turned && out_.turns.back().E_m > 0) {
      size = gain / out_.turns.back().E_m;
    } else if (out_.records.size() < 2) {
      // The first increment already failed (a state at, or just below, its own limit load, such
      // as one written mid-path by MD): no secant yet, so the strain is sized by E_m there.
      size = initial_E_m_ > 0 ? gain / initial_E_m_ : set_.deps;
    } else {
      size = takeover_strain(out_.records, gain);
    }
    l.e1 = direction_ * size * step_ / nominal_;
  } else {
    const double goal = next_turn_ < turns_.size() ? (direction_ > 0 ? turns_[next_turn_] : 0.0) : set_.q_max;
    // On the grid of the step (the state's own q/P, ~1e-7, would otherwise leave a sliver at the end).
    tg.q = direction_ > 0 ? step_ * (std::floor(q_ / step_ + 1e-3) + 1) : step_ * (std::ceil(q_ / step_ - 1e-3) - 1);
    const double snap = 1e-9 * std::max(1.0, std::abs(goal));  // no sliver increment from round-off
    if ((direction_ > 0 && tg.q >= goal - snap) || (direction_ < 0 && tg.q <= goal + snap)) {
      tg.q = goal;
      tg.final_step = next_turn_ >= turns_.size();
    }
    l.sigma[0] = lateral_ + tg.q * P_;
  }
  return tg;
}

// Previous increment as predictor, scaled by the ratio of the load steps (same direction only).
Eigen::VectorXd PathRunner::predictor(const Loading& l) const {
  Eigen::VectorXd guess;
  if (takeover_ && last_dq_.size() && last_e1_ * l.e1 > 0) guess = (l.e1 / last_e1_) * last_dq_;
  else if (!takeover_ && last_dq_.size() && last_direction_ == direction_) guess = (step_ / last_step_) * last_dq_;
  return guess;
}

// One try of the next increment: solved, or crossed by relaxation, or failed (then halved,
// renetworked, taken over by strain increments, or the end of the path).
Outcome PathRunner::increment() {
  const Target tg = next_target();
  Loading l = tg.load;
  const bool may_relax = by_strain() && set_.relax_steps > 0;
  // Right after a snap, the next increment is tried once, by Newton alone, before MD crosses it:
  // snaps come in series on a softening network, and halving there, or the pseudo-transient
  // continuation, only costs iterations (the continuation fails on most such tries: on C-1-10000
  // skipping it there saves 20% of the path's CPU for the same limit load; docs/static-solver.md).
  const bool after_snap = may_relax && last_relaxed_;
  NewtonOutcome nw = solver_->solve(l, predictor(l), !after_snap);
  if (nw.stopped) return stopped();
  const int relax_after = last_relaxed_ ? 0 : set_.relax_after_halvings;
  const int halving_limit = may_relax      ? std::min(set_.max_halvings, relax_after)
                            : takes_over(nw) ? std::min(set_.max_halvings, set_.takeover_after_halvings)
                                             : set_.max_halvings;
  long relax_md_steps = 0;
  if (!nw.converged && halvings_ >= halving_limit && solver_->rattlers() > 0) {
    // Grains that carry nothing any more leave the network, and the increment is tried again on
    // the smaller network, halvings and all.
    solver_->renetwork(out_);
    last_dq_.resize(0);
    step_ = nominal_;
    halvings_ = 0;
    return Outcome::Retry;
  }
  if (!nw.converged && may_relax && halvings_ >= halving_limit && !cross_snap(l, nw, relax_md_steps))
    return Outcome::End;
  if (!nw.converged) {
    if (halvings_ < halving_limit && relax_md_steps == 0) {
      step_ *= 0.5;
      ++halvings_;
      return Outcome::Retry;
    }
    return failed(nw, l, tg, relax_md_steps);
  }
  if (!record(nw, l, relax_md_steps)) return Outcome::End;
  return advance(tg, l, relax_md_steps);
}

// No equilibrium near the last one however small the strain step: a snap-through, crossed by
// MD relaxation, then the relaxed state brought to equilibrium by Newton at zero strain (nw, l
// and relax_md_steps then describe that increment). False (the end of the path) when MD fails.
bool PathRunner::cross_snap(Loading& l, NewtonOutcome& nw, long& relax_md_steps) {
  // The strain crossed is the smallest that failed, and no more than the first increment's or
  // the last one that needed no relaxation (a secant taken across a snap can ask for a hundred
  // times that, and MD then starts far from equilibrium).
  double e_first = std::abs(out_.records.size() > 1 ? out_.records[1].eps_a - out_.records[0].eps_a : l.e1);
  // A first stress increment far short of its load step (a state whose own q/P lies just below
  // the step's grid starts with a sliver to it) counts as the full step it was asked for; else
  // every snap would be crossed a sliver of strain at a time (docs/static-solver.md, "The sliver
  // first increment").
  if (!strain_control_ && out_.records.size() > 1) {
    const double asked = nominal_ / std::pow(2.0, out_.records[1].halvings);
    const double made = std::abs(out_.records[1].q_over_P - out_.records[0].q_over_P);
    if (made > 0 && made < 0.5 * asked) e_first *= asked / made;
  }
  const double e_cap = last_smooth_e1_ > 0 ? std::min(last_smooth_e1_, e_first) : e_first;
  const double e_relax = std::copysign(std::min(std::abs(l.e1), e_cap), l.e1);
  const Crossing cr = solver_->cross(e_relax, l, out_);
  if (cr.stopped) {
    stopped();
    return false;
  }
  if (cr.md_failed) {
    out_.end = failed_crossing_end(cr.report.force, cr.report.torque, cr.report.stress, out_.q_peak,
                                   set_.verify_tol);
    const bool lost = out_.end == PathEnd::NetworkLost, creeps = out_.end == PathEnd::LimitLoad;
    char buf[500];
    if (creeps) {
      std::snprintf(buf, sizeof buf,
                    "the network creeps at q/P = %.6g (eps_a %.6g): MD relaxation at fixed axial strain did not bring "
                    "it to rest in %ld steps (max force %.3g a^2 P, torque %.3g a^3 P, lateral stress error %.3g P: "
                    "inside the SPEC's tolerance, not the crossing's); its limit load is the peak reached, %.6g",
                    q_, out_.records.back().eps_a, cr.steps, cr.report.force, cr.report.torque, cr.report.stress,
                    out_.q_peak);
      out_.info.message = buf;
      return false;
    }
    std::snprintf(buf, sizeof buf,
                  "the network could not be brought back to equilibrium from q/P = %.6g: MD relaxation at fixed "
                  "axial strain ended after %ld steps with max force %.3g a^2 P, torque %.3g a^3 P, lateral "
                  "stress error %.3g P (%s)%s",
                  q_, cr.steps, cr.report.force, cr.report.torque, cr.report.stress,
                  lost ? "the network has come apart" : "the network has come apart or lost its lateral support",
                  lost ? "; its limit load is the peak reached before" : "");
    out_.info.message = buf;
    return false;
  }
  relax_md_steps = cr.steps;
  l.e1 = 0;
  nw = cr.nw;
  return true;
}

// After an accepted increment: the current q/P and the peak, the loading held from here, the
// ends (limit load, q-max), the step grown back, the turning points.
Outcome PathRunner::advance(const Target& tg, const Loading& l, long relax_md_steps) {
  const double q_before = q_;
  q_ = by_strain() ? out_.records.back().q_over_P : tg.q;
  if (q_ > q_rise_ + set_.limit_q_tolerance) {  // a rise that counts (not a plateau's drift)
    q_rise_ = q_;
    eps_at_peak_ = out_.records.back().eps_a;
  }
  out_.q_peak = std::max(out_.q_peak, q_);
  report_progress();
  load_.sigma = l.sigma;
  if (by_strain()) load_.sigma[0] = out_.records.back().sigma[0];
  if (limit_reached(q_before, relax_md_steps)) return Outcome::End;
  // Grow the step back after a success.
  if (halvings_ > 0) {
    step_ = std::min(nominal_, 2 * step_);
    --halvings_;
  }
  if (by_strain() ? direction_ > 0 && q_ >= set_.q_max - 1e-9 * std::max(1.0, set_.q_max) : tg.final_step) {
    out_.end = PathEnd::ReachedQmax;
    out_.info.message = "reached q-max";
    return Outcome::End;
  }
  turn();
  return Outcome::Accepted;
}

// Whether a stress increment that fails for good gives way to strain increments (the takeover):
// on loading only, and at the very first increment only where Newton failed to converge (a
// singular tangent there is a mechanism of the network as given, which strain increments do not
// remove).
bool PathRunner::takes_over(const NewtonOutcome& nw) const {
  const bool can_take_over = out_.records.size() >= 2 || !nw.singular;
  return !strain_control_ && !takeover_ && set_.strain_takeover && direction_ > 0 && can_take_over;
}

// An increment that failed for good: stress increments give way to strain increments (the
// takeover, on loading only), or the path ends and says why.
Outcome PathRunner::failed(const NewtonOutcome& nw, const Loading& l, const Target& tg, long relax_md_steps) {
  if (takes_over(nw)) {
    takeover_ = true;  // strain increments from here (to the next turning point): full size
    if (out_.records.size() < 2) initial_E_m_ = network_young_modulus(solver_->base().state);
    if (out_.takeover_q < 0) out_.takeover_q = q_;
    step_ = nominal_;
    halvings_ = 0;
    last_dq_.resize(0);
    return Outcome::Retry;
  }
  out_.end = nw.singular ? PathEnd::Singular : PathEnd::NoEquilibrium;
  char buf[400];
  if (relax_md_steps > 0)
    std::snprintf(buf, sizeof buf,
                  "no equilibrium of the network found from q/P = %.6g: the state MD relaxation reached (%ld "
                  "steps) could not be brought to the Newton tolerance (last scaled residual %.3g)",
                  q_, relax_md_steps, nw.trial.scaled);
  else if (takeover_)
    std::snprintf(buf, sizeof buf,
                  "no equilibrium of the network found from q/P = %.6g for an axial strain increment of %.3g "
                  "(strain increments took over at q/P = %.6g; halved %d times, last scaled residual %.3g)",
                  q_, l.e1, out_.takeover_q, halvings_, nw.trial.scaled);
  else
    std::snprintf(buf, sizeof buf,
                  "no equilibrium of the network found from q/P = %.6g towards %.6g (increment halved %d times, "
                  "last scaled residual %.3g): the network cannot carry the load (end of regime I)",
                  q_, strain_control_ ? q_ : tg.q, halvings_, nw.trial.scaled);
  out_.info.message = buf;
  return Outcome::End;
}

// The converged increment accepted, verified independently and recorded; false (the end of the
// path) when it fails the check.
bool PathRunner::record(const NewtonOutcome& nw, const Loading& l, long relax_md_steps) {
  const Base before = solver_->accept_increment(nw.trial);
  last_dq_ = nw.trial.dq;
  last_e1_ = takeover_ ? l.e1 : 0.0;
  if (by_strain() && relax_md_steps == 0) last_smooth_e1_ = std::abs(l.e1);
  last_relaxed_ = relax_md_steps > 0;
  last_step_ = step_;
  last_direction_ = direction_;
  const auto tv = std::chrono::steady_clock::now();
  IncrementRecord rec = verify(before, solver_->base(), nw.trial, l, P_, L0_, V0_);
  out_.verify_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - tv).count();
  rec.iterations = nw.iterations;
  solver_->count_increment(rec);
  rec.halvings = halvings_;
  rec.relax_md_steps = relax_md_steps;
  if (set_.stability) {
    solver_->stability(before, nw.trial, l, rec);
    if (rec.det_sign < 0 && out_.unstable_q < 0) out_.unstable_q = rec.q_over_P;
  }
  out_.records.push_back(rec);
  if (rec.n_new_contacts > 0 && out_.new_contacts_q < 0) out_.new_contacts_q = rec.q_over_P;
  const bool ok = rec.residual < set_.verify_tol && rec.coulomb_excess <= 1e-9 && rec.min_slip_work >= -1e-12;
  if (ok) return true;
  out_.end = PathEnd::VerificationFailed;
  char buf[400];
  std::snprintf(buf, sizeof buf, "increment at q/P = %.6g failed the independent check: residual %.3g, "
                "Coulomb excess %.3g, slip work %.3g", rec.q_over_P, rec.residual, rec.coulomb_excess,
                rec.min_slip_work);
  out_.info.message = buf;
  return false;
}

// Strain increments that took stress control over, on loading: the end at the limit load.
bool PathRunner::limit_reached(double q_before, long relax_md_steps) {
  if (!(takeover_ && direction_ > 0)) return false;
  // A peak or a plateau: two strain steps in a row raised q/P by less than 1e-3 of the load
  // step (of the halved one, when strain steps had to be halved).
  // A relaxation's stress drop is a snap, not the end of the curve: it is judged by the strain
  // since the peak instead (PathSettings::limit_strain_window).
  flat_steps_ = relax_md_steps > 0 ? 0 : q_ < q_before + 1e-3 * step_ ? flat_steps_ + 1 : 0;
  const double eps_a = out_.records.back().eps_a;
  const bool past_peak =
      out_.relaxations > 0 && eps_a - eps_at_peak_ > set_.limit_strain_window * std::abs(eps_at_peak_);
  if (!(flat_steps_ >= 2 || past_peak)) return false;  // two in a row: one dip can be a local rearrangement
  out_.end = PathEnd::LimitLoad;
  char buf[300];
  std::snprintf(buf, sizeof buf, "q/P stopped growing at %.6g (eps_a %.6g): the limit load of the network "
                "(strain increments took over at q/P = %.6g)", out_.q_peak, eps_at_peak_, out_.takeover_q);
  out_.info.message = buf;
  return true;
}

// Turning points (stress control, and the strain increments that took it over). A turn is
// reached at or, by strain increments, just past it; the unloading goes on under the same
// control. The bottom is q = 0: stress increments snap onto it, strain decrements end within
// 1e-3 of the load step or just below, and the reloading is stress-controlled again.
void PathRunner::turn() {
  if (strain_control_ || next_turn_ >= turns_.size()) return;
  if (direction_ > 0 && q_ >= turns_[next_turn_]) {
    direction_ = -1;
    flat_steps_ = 0;
    last_dq_.resize(0);  // the loading increment is no predictor of the (elastic) unloading
    out_.turns.push_back(turning_point(solver_->base().state, out_.records));
  } else if (direction_ < 0 && q_ <= 1e-3 * nominal_) {
    direction_ = 1;
    ++next_turn_;
    if (takeover_) {
      takeover_ = false;
      step_ = nominal_;
      halvings_ = 0;
      last_dq_.resize(0);
    }
  }
}

// Every progress_seconds (PathSettings::on_progress): where the path is, its rate, and (stress
// control) the time left to q-max at that rate.
void PathRunner::report_progress() {
  if (set_.progress_seconds <= 0 || !set_.on_progress) return;
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_report_).count() < set_.progress_seconds) return;
  last_report_ = now;
  const IncrementRecord& r = out_.records.back();
  PathProgress p;
  p.increment = out_.records.size() - 1;
  p.q_over_P = r.q_over_P;
  p.eps_a = r.eps_a;
  p.eps_v = r.eps_v;
  p.n_sliding = r.n_sliding;
  p.n_open = r.n_open;
  p.seconds = std::chrono::duration<double>(now - t0_).count();
  const double rate = (r.q_over_P - out_.records.front().q_over_P) / p.seconds;  // q/P per second
  // Not below 0: the verified q/P of the last increment can pass q-max by round-off.
  if (!by_strain() && set_.unload_at.empty() && rate > 0)
    p.seconds_left = std::max(0.0, (set_.q_max - r.q_over_P) / rate);
  set_.on_progress(p);
}

PathResult PathRunner::finish(std::clock_t c0) {
  if (out_.end == PathEnd::MaxIncrements) out_.info.message = "increment budget exhausted";
  const State& last = solver_->base().state;
  if (set_.certify_failure &&
      (out_.end == PathEnd::NoEquilibrium || out_.end == PathEnd::Singular || limit_end(out_.end)))
    out_.capacity = certify_failure(last, P_, limit_end(out_.end) ? out_.q_peak : q_, limit_end(out_.end));
  out_.q_end = q_;
  out_.final_state = last;
  out_.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  out_.cpu_seconds = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  out_.info.status = to_status(out_.end);
  out_.info.iterations = static_cast<long>(out_.records.size()) - 1;
  out_.info.seconds = out_.seconds;
  solver_->add_totals(out_);
  return std::move(out_);
}

}  // namespace

TangentCheck check_increment_tangent(const State& s, int law_substeps, double strain, double noise, unsigned seed,
                                     bool closed_form) {
  const Base b = make_base(s, law_substeps);
  const DofLayout& d = b.net.dofs;
  const double P = contact_stress(s).trace() / 3, a = b.net.mean_diameter;
  const Loading load{Vec3(P, P, P), false, 0};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-1, 1);
  // Grain motions of `noise` a, rotations of `noise` rad, strains of `noise`: a direction's scale.
  auto random_dofs = [&](double size) {
    Eigen::VectorXd q(d.size());
    for (int i = 0; i < d.size(); ++i) q[i] = size * uni(rng) * (i < 3 * d.active ? a : 1.0);
    return q;
  };
  Eigen::VectorXd dq = random_dofs(noise);
  dq[d.strain(0)] += strain;
  const Trial t = evaluate(b, dq, load, a, P);
  const TangentInput in = tangent_input(b, t, closed_form);
  TangentAssembler assembler(b.net);
  SparseMatrix exact, approx;
  assembler.assemble(in.net, in.dft_dh, load.sigma, 0, -1, exact, approx, 0, in.exact_blocks);
  const Eigen::VectorXd scale = residual_scale(b.net, a, P);
  TangentCheck out;
  out.contacts = static_cast<int>(in.net.contacts.size());
  for (const NetworkContact& c : in.net.contacts) out.sliding += c.status == ContactStatus::Sliding;
  const double h = 1e-4;  // of the direction's size: 1e-3 crossed a Coulomb kink on C-1-100000
  for (int k = 0; k < 3; ++k) {
    const Eigen::VectorXd v = random_dofs(noise);
    const Eigen::VectorXd fd = (evaluate(b, dq + h * v, load, a, P).R - evaluate(b, dq - h * v, load, a, P).R) / (2 * h);
    const Eigen::VectorXd jv = -(exact * v);
    out.max_relative_error =
        std::max(out.max_relative_error, scale.cwiseProduct(jv - fd).norm() / scale.cwiseProduct(jv).norm());
  }
  return out;
}

PathResult StaticPath::run(const State& initial) const {
  const std::clock_t c0 = std::clock();
  PathRunner runner(initial, settings_);
  return runner.run(c0);
}

}  // namespace qg::statics
