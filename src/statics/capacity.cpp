#include "quasigran/statics/capacity.hpp"

#include "quasigran/statics/indeterminacy.hpp"
#include "ipopt_status.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include <Eigen/CholmodSupport>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace qg::statics {

const char* capacity_status(Status s) {
  switch (s) {
    case Status::Success: return "success";
    case Status::Unbounded: return "unbounded";
    case Status::Rejected: return "certificate rejected";
    case Status::Stopped: return "stopped";
    default: return "solver failed";
  }
}

namespace {

using RowMatrix = Eigen::SparseMatrix<double, Eigen::RowMajor>;
constexpr double kInf = 2e19;   // Ipopt's default infinity is 1e19
constexpr double kTMax = 1e3;   // q/P at this bound means "unbounded"

// The scaled problem: x = forces / (P d^2) in each contact's frame, then t = q/P.
// Constraints: rows of A (grain balance, then the 3 stress rows: (A x)_a = -sum f_a r_a / (P d^3)),
// with v t added to stress row 1, equal to 0 (grains) and -v (stress), v = V / d^3; then one
// cone constraint mu^2 fn^2 - ft1^2 - ft2^2 >= 0 per frictional contact.
struct Problem {
  RowMatrix A;
  int nx = 0, grain_rows = 0;
  double v = 0, mu = 0;
  std::vector<int> cone;  // first unknown of each frictional contact
  std::vector<bool> is_fn;
  std::vector<double> x0;  // Ipopt's start: stored forces, fn floored, ft pulled inside the cone
  std::vector<double> xs;  // the stored forces as they are (in equilibrium)
  // Filled by finalize_solution.
  std::vector<double> x, lambda;
  Ipopt::SolverReturn status = Ipopt::INTERNAL_ERROR;
  // Reports after each iteration (CapacitySettings::progress), timed from `start`.
  const ProgressCallback* progress = nullptr;
  const std::atomic<bool>* stop_requested = nullptr;  // CapacitySettings::stop_requested
  int max_iter = 0;
  std::chrono::steady_clock::time_point start;
  UnknownLayout layout;  // the network contacts' first unknowns

  // The equality rows at (x, t): A x with v t added to stress row 1, and their targets.
  Eigen::VectorXd equality_rows(const double* forces, double t) const {
    Eigen::VectorXd g = A * Eigen::Map<const Eigen::VectorXd>(forces, nx);
    g[grain_rows] += v * t;
    return g;
  }
  double row_target(Eigen::Index r) const { return r < grain_rows ? 0.0 : -v; }
};

// The cone is written mu^2 fn^2 - |ft|^2 >= 0 with the bound fn >= 0, not as the smooth concave
// mu fn - sqrt(|ft|^2 + eps^2) >= 0 (strictly inside the cone): its curvature 1/eps at ft = 0,
// where every contact of a state assembled without friction sits, stalls Ipopt
// (docs/indeterminacy.md, "Capacity").
class CapacityNlp : public Ipopt::TNLP {
 public:
  explicit CapacityNlp(Problem& p) : p_(p) {}
  using Index = Ipopt::Index;
  using Number = Ipopt::Number;

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = p_.nx + 1;
    m = static_cast<Index>(p_.A.rows() + static_cast<Eigen::Index>(p_.cone.size()));
    nnz_jac = static_cast<Index>(p_.A.nonZeros() + 1 + 3 * static_cast<Eigen::Index>(p_.cone.size()));
    nnz_h = static_cast<Index>(3 * p_.cone.size());
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* xl, Number* xu, Index m, Number* gl, Number* gu) override {
    for (Index i = 0; i + 1 < n; ++i) {
      xl[i] = p_.is_fn[i] ? 0.0 : -kInf;
      xu[i] = kInf;
    }
    xl[n - 1] = -kInf;
    xu[n - 1] = kTMax;
    const Index eq = static_cast<Index>(p_.A.rows());
    for (Index r = 0; r < eq; ++r) gl[r] = gu[r] = p_.row_target(r);
    for (Index r = eq; r < m; ++r) {
      gl[r] = 0;
      gu[r] = kInf;
    }
    return true;
  }
  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number*, Number*, Index, bool init_lambda,
                          Number*) override {
    if (init_z || init_lambda || !init_x) return false;
    for (Index i = 0; i + 1 < n; ++i) x[i] = p_.x0[i];
    x[n - 1] = 0;
    return true;
  }
  bool eval_f(Index n, const Number* x, bool, Number& f) override {
    f = -x[n - 1];
    return true;
  }
  bool eval_grad_f(Index n, const Number*, bool, Number* g) override {
    std::fill(g, g + n, 0.0);
    g[n - 1] = -1;
    return true;
  }
  bool eval_g(Index n, const Number* x, bool, Index, Number* g) override {
    Eigen::Map<Eigen::VectorXd>(g, p_.A.rows()) = p_.equality_rows(x, x[n - 1]);
    Index r = static_cast<Index>(p_.A.rows());
    for (int c : p_.cone) g[r++] = p_.mu * p_.mu * x[c] * x[c] - x[c + 1] * x[c + 1] - x[c + 2] * x[c + 2];
    return true;
  }
  bool eval_jac_g(Index n, const Number* x, bool, Index, Index, Index* row, Index* col, Number* val) override {
    Index k = 0;
    if (!val) {
      for (Eigen::Index r = 0; r < p_.A.outerSize(); ++r)
        for (RowMatrix::InnerIterator it(p_.A, r); it; ++it, ++k) {
          row[k] = static_cast<Index>(r);
          col[k] = static_cast<Index>(it.col());
        }
      row[k] = p_.grain_rows;
      col[k++] = n - 1;
      Index r = static_cast<Index>(p_.A.rows());
      for (int c : p_.cone) {
        for (int j = 0; j < 3; ++j, ++k) {
          row[k] = r;
          col[k] = c + j;
        }
        ++r;
      }
      return true;
    }
    for (Eigen::Index r = 0; r < p_.A.outerSize(); ++r)
      for (RowMatrix::InnerIterator it(p_.A, r); it; ++it) val[k++] = it.value();
    val[k++] = p_.v;
    for (int c : p_.cone) {
      val[k++] = 2 * p_.mu * p_.mu * x[c];
      val[k++] = -2 * x[c + 1];
      val[k++] = -2 * x[c + 2];
    }
    return true;
  }
  // Hessian of the Lagrangian: only the cones are nonlinear, lambda diag(2 mu^2, -2, -2).
  bool eval_h(Index, const Number*, bool, Number, Index, const Number* lambda, bool, Index, Index* row, Index* col,
              Number* val) override {
    Index k = 0;
    const Index eq = static_cast<Index>(p_.A.rows());
    for (std::size_t i = 0; i < p_.cone.size(); ++i) {
      const int c = p_.cone[i];
      for (int j = 0; j < 3; ++j, ++k) {
        if (!val) {
          row[k] = col[k] = c + j;
        } else {
          const double l = lambda[eq + static_cast<Index>(i)];
          val[k] = j == 0 ? 2 * p_.mu * p_.mu * l : -2 * l;
        }
      }
    }
    return true;
  }
  // The objective is -t: the iterate's q/P is -obj_value.
  bool intermediate_callback(Ipopt::AlgorithmMode, Index iter, Number obj_value, Number, Number, Number, Number,
                             Number, Number, Number, Index, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    if (p_.progress && *p_.progress) {
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - p_.start).count();
      (*p_.progress)(Progress{"ipopt", iter, p_.max_iter, -obj_value, seconds});
    }
    return !(p_.stop_requested && *p_.stop_requested);  // false: Ipopt stops (User_Requested_Stop)
  }
  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number*, const Number*, Index m,
                         const Number*, const Number* lambda, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    p_.status = status;
    p_.x.assign(x, x + n);
    p_.lambda.assign(lambda, lambda + m);
  }

 private:
  Problem& p_;
};

// The stored forces' stress: (1/V) sum f (x) r.
Mat3 network_stress(const Network& net) {
  Mat3 s = Mat3::Zero();
  for (const auto& c : net.contacts)
    if (c.status != ContactStatus::Open) s += c.force() * c.r.transpose();
  return s / net.volume;
}

// The capacity network: every force-carrying contact with its full cone, stress rows on the diagonal.
Network capacity_network(const Network& in) {
  Network net = in;
  net.dofs.strains = static_cast<int>(StrainDofs::Diagonal);
  for (auto& c : net.contacts)
    if (c.status != ContactStatus::Open) c.status = net.frictional ? ContactStatus::Sticking : ContactStatus::Frictionless;
  net.assign_rows();
  return net;
}

// Rows of A kept for Ipopt. Each trivial mechanism q (A^T q = 0) makes the rows it touches
// linearly dependent; one row per mechanism, one where q is non-zero, goes:
// - the 3 translations: the force rows of active grain 0 (they follow from all the others);
// - the free spin of a frictional grain with 2 contacts, about e = p1 - p2 (its contact points):
//   q has theta = e there, so the grain's torque row along the largest component of e goes.
std::vector<int> independent_rows(const Network& net) {
  const DofLayout& d = net.dofs;
  std::vector<bool> drop(static_cast<std::size_t>(d.size()), false);
  for (int k = 0; k < 3; ++k) drop[d.translation(0) + k] = true;
  if (d.rotations) {
    std::vector<std::vector<Vec3>> points(static_cast<std::size_t>(d.active));
    for (const auto& c : net.contacts) {
      if (c.status == ContactStatus::Open) continue;
      points[c.ai].push_back(c.lever_i * c.n);
      points[c.aj].push_back(-c.lever_j * c.n);
    }
    for (int a = 0; a < d.active; ++a) {
      if (points[a].size() != 2) continue;
      const Vec3 e = points[a][0] - points[a][1];
      int k = 0;
      for (int b = 1; b < 3; ++b)
        if (std::abs(e[b]) > std::abs(e[k])) k = b;
      drop[d.rotation(a) + k] = true;
    }
  }
  std::vector<int> keep;
  for (int r = 0; r < d.size(); ++r)
    if (!drop[r]) keep.push_back(r);
  return keep;
}

// Primal certificate, checked contact by contact (no matrix): net force and torque on every
// grain, the stress, the cones.
void check_primal(const Network& net, const UnknownLayout& u, const std::vector<double>& x, double F0, double P,
                  double critical_tol, CapacityResult& r) {
  const int na = net.dofs.active;
  std::vector<Vec3> force(static_cast<std::size_t>(na), Vec3::Zero()), torque(force);
  Mat3 sigma = Mat3::Zero();
  double mean_fn = 0;
  int n = 0;
  const double mu = net.material.mu;
  r.fn.assign(net.contacts.size(), 0.0);
  r.ft1 = r.ft2 = r.fn;
  for (std::size_t k = 0; k < net.contacts.size(); ++k) {
    const NetworkContact& c = net.contacts[k];
    if (u.first[k] < 0) continue;
    const double fn = F0 * x[u.first[k]];
    const double f1 = net.frictional ? F0 * x[u.first[k] + 1] : 0.0, f2 = net.frictional ? F0 * x[u.first[k] + 2] : 0.0;
    r.fn[k] = fn;
    r.ft1[k] = f1;
    r.ft2[k] = f2;
    const Vec3 f = fn * c.n + f1 * c.t1 + f2 * c.t2;  // on j
    force[c.aj] += f;
    force[c.ai] -= f;
    torque[c.ai] -= c.lever_i * c.n.cross(f);
    torque[c.aj] -= c.lever_j * c.n.cross(f);
    sigma += f * c.r.transpose();
    mean_fn += fn;
    ++n;
  }
  sigma /= net.volume;
  mean_fn /= std::max(n, 1);
  const double d = net.mean_diameter;
  for (int a = 0; a < na; ++a) {
    r.force_residual = std::max(r.force_residual, force[a].norm() / F0);
    if (net.frictional) r.torque_residual = std::max(r.torque_residual, torque[a].norm() / (F0 * d));
  }
  r.q_over_p = sigma(0, 0) / P - 1;
  r.stress_residual = std::max(std::abs(sigma(1, 1) - P), std::abs(sigma(2, 2) - P)) / P;
  for (std::size_t k = 0; k < net.contacts.size(); ++k) {
    if (u.first[k] < 0) continue;
    const double ft = std::hypot(r.ft1[k], r.ft2[k]);
    r.sign_violation = std::max(r.sign_violation, -r.fn[k] / mean_fn);
    if (net.frictional) r.cone_violation = std::max(r.cone_violation, (ft - mu * r.fn[k]) / mean_fn);
    const bool opening = r.fn[k] <= critical_tol * mean_fn;
    const bool limit = net.frictional && ft >= (1 - critical_tol) * mu * r.fn[k];
    if (opening || limit) {
      r.critical.push_back({net.contacts[k].state_index, opening});
      ++(opening ? r.opening_critical : r.sliding_critical);
    }
  }
  r.sign_violation = std::max(r.sign_violation, 0.0);
  r.cone_violation = std::max(r.cone_violation, 0.0);
}

// Ipopt meets the inequalities only up to its tolerance (through slacks), so the returned
// forces may leave a cone by ~1e-6 <fn>. Move them towards the start point x0 (the stored
// forces xs, inside every cone at rest, in equilibrium up to the state's own residual) by the
// smallest theta in [0, 1] that brings every contact inside: the cones are convex, so the
// concave g = mu fn - |ft| along the segment stays above its chord. Equilibrium changes by
// theta times the start point's residual (checked afterwards, like everything else).
void pull_inside_cones(const Problem& p, std::vector<double>& x) {
  auto g = [&](const std::vector<double>& v, int c) { return p.mu * v[c] - std::hypot(v[c + 1], v[c + 2]); };
  double theta = 0;
  for (int c : p.cone) {
    const double g0 = g(x, c), g1 = g(p.xs, c);
    if (g0 < 0 && g1 > 0) theta = std::max(theta, -g0 / (g1 - g0));
  }
  for (int i = 0; i < p.nx; ++i)
    if (p.is_fn[i] && x[i] < 0 && p.xs[i] > 0) theta = std::max(theta, -x[i] / (p.xs[i] - x[i]));
  if (theta == 0) return;
  theta = std::min(1.0, theta * (1 + 1e-9) + 1e-15);
  for (int i = 0; i < p.nx; ++i) x[i] = (1 - theta) * x[i] + theta * p.xs[i];
}

// Each force outside its cone to its nearest point in it (fn < 0 without friction: fn = 0).
void project_onto_cones(const Problem& p, std::vector<double>& x) {
  if (p.cone.empty())
    for (int i = 0; i < p.nx; ++i)
      if (p.is_fn[i]) x[i] = std::max(x[i], 0.0);
  for (int c : p.cone) {
    const double fn = x[c], ft = std::hypot(x[c + 1], x[c + 2]);
    if (ft <= p.mu * fn) continue;
    // Onto the ray (1, mu) of the (fn, |ft|) plane, |ft| shrunk by 1e-12 more so that round-off
    // leaves it inside; the polar cone goes to the apex.
    const double on = std::max(0.0, (fn + p.mu * ft) / (1 + p.mu * p.mu));
    const double scale = ft > 0 ? (1 - 1e-12) * p.mu * on / ft : 0.0;
    x[c] = on;
    x[c + 1] *= scale;
    x[c + 2] *= scale;
  }
}

// b - g(x) on Ipopt's equality rows (0 on the grain rows, -v on the stress rows; t = x[nx]).
Eigen::VectorXd row_residual(const Problem& p, const std::vector<double>& x) {
  Eigen::VectorXd r = -p.equality_rows(x.data(), x[static_cast<std::size_t>(p.nx)]);
  for (Eigen::Index k = 0; k < r.size(); ++k) r[k] += p.row_target(k);
  return r;
}

// The metric of project_and_rebalance, block-diagonal per contact: s^2 I (s its slack: mu fn -
// |ft|, or fn without friction) plus f f^T, its own force, since scaling a force keeps it in
// its cone, also on the cone's boundary.
Eigen::SparseMatrix<double> rebalance_weights(const Problem& p, const std::vector<double>& x) {
  std::vector<Eigen::Triplet<double>> entries;
  const bool frictional = !p.cone.empty();
  const int k = frictional ? 3 : 1;
  for (int i = 0; i < p.nx; ++i) {
    if (!p.is_fn[i]) continue;
    const double slack = std::max(0.0, frictional ? p.mu * x[i] - std::hypot(x[i + 1], x[i + 2]) : x[i]);
    for (int a = 0; a < k; ++a)
      for (int b = 0; b < k; ++b)
        entries.emplace_back(i + a, i + b, x[i + a] * x[i + b] + (a == b ? slack * slack : 0.0));
  }
  Eigen::SparseMatrix<double> W(p.nx, p.nx);
  W.setFromTriplets(entries.begin(), entries.end());
  return W;
}

// The second way inside, for where the pull fails. Ipopt meets mu^2 fn^2 - |ft|^2 >= 0 to
// ~1e-10, so a contact that opens (fn ~ 1e-8 P d^2) can leave its cone by |ft| ~ 1e-5; and a
// stored force at its Coulomb limit gives the pull theta ~ 1. Here the forces are projected onto
// their cones, then equilibrium is restored by the least change dx in the metric of
// rebalance_weights (min dx^T W^-1 dx + dt^2 with A dx + v dt e_1 = the residual: affine
// scaling), in which a contact moves by its room inside the cone squared, or along its own force,
// and the load t moves too (near the capacity the collapse mechanism is a null vector of the
// grains' part alone); then projected again, up to 8 times or until the residual is below 1e-12
// (forces in P d^2). The regularization is 1e-20 of M's largest diagonal entry: at 1e-14 the
// residual of C-1-1e+06 stalled at 6e-6, left in the null space of the contacts at their cones.
// Returns false when it did not converge or the solve failed (x is then left as it stands; the
// caller keeps the better of the two ways by its checks).
bool project_and_rebalance(const Problem& p, std::vector<double>& x) {
  using ColMatrix = Eigen::SparseMatrix<double>;
  const ColMatrix A = p.A;
  for (int pass = 0; pass < 8; ++pass) {
    project_onto_cones(p, x);
    const Eigen::VectorXd rho = row_residual(p, x);
    if (rho.lpNorm<Eigen::Infinity>() < 1e-12) return true;
    const ColMatrix W = rebalance_weights(p, x);
    ColMatrix M = A * W * A.transpose();
    M.coeffRef(p.grain_rows, p.grain_rows) += p.v * p.v;  // t moves too (weight 1)
    const double reg = 1e-20 * std::max(M.diagonal().maxCoeff(), 1e-300);
    for (Eigen::Index k = 0; k < M.rows(); ++k) M.coeffRef(k, k) += reg;
    Eigen::CholmodSupernodalLLT<ColMatrix, Eigen::Lower> llt;
    llt.cholmod().print = 0;  // a failed LLT is handled here: no stderr line
    llt.compute(M);
    if (llt.info() != Eigen::Success) return false;
    const Eigen::VectorXd lam = llt.solve(rho);
    const Eigen::VectorXd dx = W * (A.transpose() * lam);
    if (!dx.allFinite() || !std::isfinite(lam[p.grain_rows])) return false;
    for (int i = 0; i < p.nx; ++i) x[i] += dx[i];
    x[static_cast<std::size_t>(p.nx)] += p.v * lam[p.grain_rows];
  }
  project_onto_cones(p, x);
  return false;
}

// Dual certificate: y (one per row of A) with y_1 = 1/v on stress row 1 and A^T y in the dual
// cone at every contact bounds t <= y.b (weak duality). Ipopt's equality multipliers are that y
// up to round-off; an isotropic extension rate beta on the stress rows repairs the round-off
// (it adds beta |r| / d to every contact's normal component), then y is rescaled.
double dual_bound(const Problem& p, const Network& net, const UnknownLayout& u, double& beta) {
  Eigen::VectorXd y = Eigen::Map<const Eigen::VectorXd>(p.lambda.data(), p.A.rows());
  const Eigen::VectorXd s = p.A.transpose() * y;
  const double mu = net.material.mu;
  beta = 0;
  for (std::size_t k = 0; k < net.contacts.size(); ++k) {
    const int i = u.first[k];
    if (i < 0) continue;
    const double rn = net.contacts[k].dist / net.mean_diameter;
    const double need = net.frictional ? mu * std::hypot(s[i + 1], s[i + 2]) - s[i] : -s[i];
    beta = std::max(beta, need / rn);
  }
  beta *= 1 + 1e-12;
  const int g = p.grain_rows;
  for (int a = 0; a < 3; ++a) y[g + a] -= beta;
  if (!(y[g] > 0)) return INFINITY;
  return -(y[g] + y[g + 1] + y[g + 2]) / y[g];  // y.b / (v y_1), b = -v on the stress rows
}

// The largest primal violation; +inf where any check or q/P is not a number.
double worst_violation(const CapacityResult& r) {
  const double checks[] = {r.force_residual, r.torque_residual, r.stress_residual, r.cone_violation,
                           r.sign_violation, r.q_over_p};
  for (double c : checks)
    if (!std::isfinite(c)) return INFINITY;
  return std::max({r.force_residual, r.torque_residual, r.stress_residual, r.cone_violation, r.sign_violation});
}

// Ipopt's forces brought inside every cone both ways (the pull towards the stored forces, and
// project_and_rebalance). Kept: the one with the larger q/P where both pass the certificate's
// tolerance, else the one with the smaller worst violation (the pull on a tie, and without
// trying the other where the pull is within 1e-12). p.x and r's primal checks are the kept one's.
void inside_cones(Problem& p, const Network& net, const UnknownLayout& u, double F0, double critical_tol,
                  double certificate_tol, CapacityResult& r) {
  std::vector<double> rebalanced = p.x;
  const CapacityResult before = r;
  pull_inside_cones(p, p.x);
  check_primal(net, u, p.x, F0, r.pressure, critical_tol, r);
  const double pulled = worst_violation(r);
  if (pulled <= 1e-12) return;
  project_and_rebalance(p, rebalanced);
  CapacityResult alt = before;
  check_primal(net, u, rebalanced, F0, r.pressure, critical_tol, alt);
  const double other = worst_violation(alt);
  const bool both_pass = pulled <= certificate_tol && other <= certificate_tol;
  if (both_pass ? !(alt.q_over_p > r.q_over_p) : !(other < pulled)) return;
  p.x = std::move(rebalanced);
  r = std::move(alt);
}

}  // namespace

namespace {

// The scaled problem of the capacity network: the independent rows of its equilibrium matrix,
// Ipopt's start and the stored forces.
Problem capacity_problem(const Network& net, double F0, const CapacitySettings& settings,
                         std::chrono::steady_clock::time_point start) {
  Problem p;
  p.progress = &settings.progress;
  p.stop_requested = settings.stop_requested;
  p.max_iter = settings.max_iter;
  p.start = start;
  // Drop the equations that the trivial mechanisms make redundant, so that the equality
  // Jacobian has full row rank (with them Ipopt wandered for hundreds of iterations).
  const RowMatrix full(equilibrium_matrix(net));
  const std::vector<int> keep = independent_rows(net);
  std::vector<Eigen::Triplet<double>> sel;
  for (std::size_t i = 0; i < keep.size(); ++i) sel.emplace_back(static_cast<int>(i), keep[i], 1.0);
  RowMatrix P(static_cast<Eigen::Index>(keep.size()), full.rows());
  P.setFromTriplets(sel.begin(), sel.end());
  p.A = P * full;
  p.nx = static_cast<int>(p.A.cols());
  p.grain_rows = static_cast<int>(keep.size()) - 3;
  const double d = net.mean_diameter;
  p.v = net.volume / (d * d * d);
  p.mu = net.material.mu;
  p.layout = unknown_layout(net);
  const UnknownLayout& u = p.layout;
  p.is_fn.assign(static_cast<std::size_t>(p.nx), false);
  p.x0.assign(static_cast<std::size_t>(p.nx), 0.0);
  p.xs = p.x0;
  for (std::size_t k = 0; k < net.contacts.size(); ++k) {
    const int i = u.first[k];
    if (i < 0) continue;
    const NetworkContact& c = net.contacts[k];
    p.is_fn[i] = true;
    // Start from the stored forces, pulled strictly inside the cone (interior point).
    p.xs[i] = c.fn / F0;
    p.x0[i] = std::max(c.fn, 1e-3 * F0) / F0;
    if (net.frictional) {
      p.cone.push_back(i);
      const double shrink = std::min(1.0, 0.9 * p.mu * p.x0[i] * F0 / std::max(c.ft.norm(), 1e-300));
      p.x0[i + 1] = shrink * c.ft.dot(c.t1) / F0;
      p.x0[i + 2] = shrink * c.ft.dot(c.t2) / F0;
      p.xs[i + 1] = c.ft.dot(c.t1) / F0;
      p.xs[i + 2] = c.ft.dot(c.t2) / F0;
    }
  }
  return p;
}

// One Ipopt solve of p from its start, its iterations out.
Ipopt::ApplicationReturnStatus run_ipopt(Problem& p, const CapacitySettings& settings, long& iterations) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetIntegerValue("print_level", settings.print_level);
  app->Options()->SetNumericValue("tol", settings.tol);
  app->Options()->SetIntegerValue("max_iter", settings.max_iter);
  app->Options()->SetStringValue("mu_strategy", "adaptive");
  app->Options()->SetStringValue("jac_c_constant", "yes");
  app->Options()->SetNumericValue("acceptable_tol", 1e-6);
  // Keep the iterates inside the cones: the certificate must satisfy them exactly.
  app->Options()->SetNumericValue("bound_relax_factor", 0.0);
  if (app->Initialize() != Ipopt::Solve_Succeeded) throw Error("capacity: Ipopt failed to initialize");
  Ipopt::SmartPtr<Ipopt::TNLP> nlp = new CapacityNlp(p);
  const Ipopt::ApplicationReturnStatus st = app->OptimizeTNLP(nlp);
  iterations = IsValid(app->Statistics()) ? app->Statistics()->IterationCount() : -1;
  return st;
}

// The certificates of Ipopt's answer st (p.x, p.lambda) into r: status, message, bounds, checks.
void certify(Problem& p, Ipopt::ApplicationReturnStatus st, const Network& net, double F0,
             const CapacitySettings& settings, CapacityResult& r) {
  r.upper_bound = INFINITY;
  if (st == Ipopt::User_Requested_Stop) {
    r.info.status = Status::Stopped;
    r.info.message = "stop requested";
    if (!p.x.empty()) r.q_over_p = p.x.back();  // the last iterate's t = q/P, unchecked
    return;
  }
  if (p.x.empty()) {
    r.info.status = Status::NumericalIssue;
    r.info.message = "Ipopt returned no point (" + ipopt_status_text(st) + ")";
    return;
  }
  const UnknownLayout& u = p.layout;
  inside_cones(p, net, u, F0, settings.critical_tol, settings.certificate_tol, r);
  if (p.x.back() >= kTMax * (1 - 1e-6)) {
    r.info.status = Status::Unbounded;
    r.info.message = "q/P reached the bound " + std::to_string(kTMax) + ": the network carries any deviator";
    return;
  }
  if (st != Ipopt::Solve_Succeeded && st != Ipopt::Solved_To_Acceptable_Level) {
    r.info.status = st == Ipopt::Maximum_Iterations_Exceeded ? Status::BudgetExhausted : Status::NotConverged;
    r.info.message = ipopt_status_text(st);
    return;
  }
  r.upper_bound = dual_bound(p, net, u, r.dual_repair);
  const double tol = settings.certificate_tol;
  const double worst = worst_violation(r);
  if (!(worst <= tol)) {
    r.info.status = Status::Rejected;
    r.info.message = "the force state violates equilibrium or the cones by " + std::to_string(worst);
    return;
  }
  if (!(r.upper_bound >= r.q_over_p - tol)) {
    r.info.status = Status::Rejected;
    r.info.message = "dual bound " + std::to_string(r.upper_bound) + " below the primal value";
    return;
  }
  r.info.status = Status::Success;
  r.info.message = st == Ipopt::Solve_Succeeded ? "optimal" : "acceptable";
}

// The bounds do not pin the capacity down: no dual bound, or more than 1e-4 max(1, q/P) apart.
bool wide_gap(const CapacityResult& r) {
  const double gap = r.upper_bound - r.q_over_p;
  return !std::isfinite(gap) || gap > 1e-4 * std::max(1.0, std::abs(r.q_over_p));
}

}  // namespace

const CapacityResult& RigidCapacity::solve(const Network& in) {
  result_ = {};
  const auto t0 = std::chrono::steady_clock::now();
  const Network net = capacity_network(in);
  CapacityResult r;
  r.pressure = settings_.pressure > 0 ? settings_.pressure : network_stress(net).trace() / 3;
  if (!(r.pressure > 0)) throw Error("capacity: the network carries no pressure (give one)");
  const double F0 = r.pressure * net.mean_diameter * net.mean_diameter;
  Problem p = capacity_problem(net, F0, settings_, t0);
  const Ipopt::ApplicationReturnStatus st = run_ipopt(p, settings_, r.info.iterations);
  certify(p, st, net, F0, settings_, r);
  // Ipopt's scaled test can pass far from a degenerate optimum (docs/indeterminacy.md): say so
  // where the two certified bounds do not pin the capacity down.
  if (r.info.ok() && wide_gap(r))
    r.info.message += std::isfinite(r.upper_bound)
                          ? "; the bounds are " + std::to_string(r.upper_bound - r.q_over_p) +
                                " apart: the capacity lies between them"
                          : "; no dual bound: the capacity is at least q/P";
  r.info.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  result_ = std::move(r);
  return result_;
}

nlohmann::json to_json(const CapacityResult& r, bool with_contacts) {
  nlohmann::json j{{"status", capacity_status(r.info.status)},
                   {"message", r.info.message},
                   {"pressure", r.pressure},
                   {"q_over_p", r.q_over_p},
                   {"upper_bound", std::isfinite(r.upper_bound) ? nlohmann::json(r.upper_bound) : nlohmann::json(nullptr)},
                   {"gap", std::isfinite(r.upper_bound) ? nlohmann::json(r.upper_bound - r.q_over_p) : nlohmann::json(nullptr)},
                   {"checks",
                    {{"force_over_Pd2", r.force_residual},
                     {"torque_over_Pd3", r.torque_residual},
                     {"lateral_stress_over_P", r.stress_residual},
                     {"cone_violation_over_mean_fn", r.cone_violation},
                     {"negative_fn_over_mean_fn", r.sign_violation},
                     {"dual_repair", r.dual_repair}}},
                   {"critical", {{"sliding", r.sliding_critical}, {"opening", r.opening_critical}}},
                   {"iterations", r.info.iterations},
                   {"seconds", r.info.seconds}};
  if (with_contacts) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& c : r.critical) list.push_back({{"contact", c.state_index}, {"kind", c.opening ? "opening" : "sliding"}});
    j["critical_contacts"] = list;
  }
  return j;
}

}  // namespace qg::statics
