#include "quasigran/statics/indeterminacy.hpp"

#include "quasigran/io/state_io.hpp"

#include <Eigen/Eigenvalues>
#include <SuiteSparseQR.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <memory>
#include <string_view>

namespace qg::statics {

UnknownLayout unknown_layout(const Network& net) {
  UnknownLayout u;
  u.first.assign(net.contacts.size(), -1);
  for (std::size_t c = 0; c < net.contacts.size(); ++c) {
    const ContactStatus s = net.contacts[c].status;
    if (s == ContactStatus::Open) continue;
    u.first[c] = u.size;
    u.size += s == ContactStatus::Sticking ? 3 : 1;
  }
  return u;
}

Vec3 slip_direction(const Network& net, int contact, const std::vector<Vec3>& slip) {
  const NetworkContact& c = net.contacts[contact];
  Vec3 s = slip.empty() ? Vec3::Zero() : slip[contact];
  if (s.squaredNorm() == 0) s = c.ft;
  // Only the tangential part acts: a slip direction is in the tangent plane by definition.
  s -= s.dot(c.n) * c.n;
  if (!(s.norm() > 1e-12 * std::max(c.fn, 1e-300)) || !std::isfinite(s.norm()))
    throw Error("indeterminacy: sliding contact " + std::to_string(c.state_index) + " (grains " +
                std::to_string(c.i) + ", " + std::to_string(c.j) +
                ") has no tangential force and no slip direction given");
  return s.normalized();
}

SparseMatrix equilibrium_matrix(const Network& net, const std::vector<Vec3>& slip) {
  if (!slip.empty() && slip.size() != net.contacts.size())
    throw Error("indeterminacy: slip directions for " + std::to_string(slip.size()) + " contacts, network has " +
                std::to_string(net.contacts.size()));
  const UnknownLayout u = unknown_layout(net);
  // S^T: unknowns x rows of G.
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(3 * net.contacts.size());
  const double mu = net.material.mu;
  for (std::size_t c = 0; c < net.contacts.size(); ++c) {
    const NetworkContact& nc = net.contacts[c];
    switch (nc.status) {
      case ContactStatus::Open: break;
      case ContactStatus::Frictionless: t.emplace_back(u.first[c], nc.row, 1.0); break;
      case ContactStatus::Sticking:
        for (int k = 0; k < 3; ++k) t.emplace_back(u.first[c] + k, nc.row + k, 1.0);
        break;
      case ContactStatus::Sliding: {
        const Vec3 s = slip_direction(net, static_cast<int>(c), slip);
        t.emplace_back(u.first[c], nc.row, 1.0);
        t.emplace_back(u.first[c], nc.row + 1, mu * s.dot(nc.t1));
        t.emplace_back(u.first[c], nc.row + 2, mu * s.dot(nc.t2));
        break;
      }
    }
  }
  SparseMatrix St(u.size, net.rows);
  St.setFromTriplets(t.begin(), t.end());
  SparseMatrix At = St * rigidity_matrix(net);  // unknowns x dofs
  // Torque and stress equations are moments (force x length): divide by the mean diameter.
  const double inv_d = net.mean_diameter > 0 ? 1.0 / net.mean_diameter : 1.0;
  const int first_scaled = net.dofs.rotations ? net.dofs.rotation(0) : net.dofs.grain_dofs();
  for (int col = first_scaled; col < At.outerSize(); ++col)
    for (SparseMatrix::InnerIterator it(At, col); it; ++it) it.valueRef() *= inv_d;
  At.prune(0.0);
  return SparseMatrix(At.transpose());
}

namespace {

// SuiteSparseQR's C++ interface wants CHOLMOD's long-index matrices: a view of Eigen's storage.
using LongSparse = Eigen::SparseMatrix<double, Eigen::ColMajor, SuiteSparse_long>;

cholmod_sparse view(LongSparse& M) {
  cholmod_sparse A{};
  A.nrow = static_cast<size_t>(M.rows());
  A.ncol = static_cast<size_t>(M.cols());
  A.nzmax = static_cast<size_t>(M.nonZeros());
  A.p = M.outerIndexPtr();
  A.i = M.innerIndexPtr();
  A.x = M.valuePtr();
  A.stype = 0;
  A.itype = CHOLMOD_LONG;
  A.xtype = CHOLMOD_REAL;
  A.dtype = CHOLMOD_DOUBLE;
  A.sorted = 1;
  A.packed = 1;
  return A;
}

struct CholmodCommon {
  cholmod_common cc;
  CholmodCommon() { cholmod_l_start(&cc); }
  ~CholmodCommon() { cholmod_l_finish(&cc); }
  CholmodCommon(const CholmodCommon&) = delete;
  CholmodCommon& operator=(const CholmodCommon&) = delete;
};

}  // namespace

int sparse_rank(const SparseMatrix& M, double tol, double* used_tol) {
  if (M.rows() == 0 || M.cols() == 0) {
    if (used_tol) *used_tol = 0;
    return 0;
  }
  // QR of the tall orientation: fewer columns, less fill in R; the rank is the same.
  LongSparse L = M.rows() >= M.cols() ? LongSparse(M) : LongSparse(M.transpose());
  L.makeCompressed();
  cholmod_sparse A = view(L);
  CholmodCommon common;
  cholmod_sparse* R = nullptr;
  SuiteSparse_long* E = nullptr;
  const SuiteSparse_long rank = SuiteSparseQR<double>(SPQR_ORDERING_DEFAULT, tol < 0 ? SPQR_DEFAULT_TOL : tol, 0,
                                                      &A, &R, &E, &common.cc);
  if (R) cholmod_l_free_sparse(&R, &common.cc);
  if (E) cholmod_l_free(static_cast<size_t>(L.cols()), sizeof(SuiteSparse_long), E, &common.cc);
  if (rank < 0 || common.cc.status < CHOLMOD_OK)
    throw Error("indeterminacy: SuiteSparseQR failed (CHOLMOD status " + std::to_string(common.cc.status) + ")");
  if (used_tol) *used_tol = common.cc.SPQR_tol_used;
  return static_cast<int>(rank);
}

int free_spin_count(const Network& net) {
  if (!net.dofs.rotations) return 0;
  std::vector<int> degree(static_cast<std::size_t>(net.dofs.active), 0);
  for (const auto& c : net.contacts)
    if (c.status != ContactStatus::Open) {
      ++degree[c.ai];
      ++degree[c.aj];
    }
  return static_cast<int>(std::count(degree.begin(), degree.end(), 2));
}

ForceIndeterminacy& ForceIndeterminacy::compute(const Network& net, const std::vector<Vec3>& slip) {
  info_ = Info::NotComputed;
  counts_ = {};
  IndeterminacyCounts& c = counts_;
  c.grains = net.dofs.active;
  c.sticking = static_cast<int>(net.count(ContactStatus::Sticking));
  c.sliding = static_cast<int>(net.count(ContactStatus::Sliding));
  c.frictionless = static_cast<int>(net.count(ContactStatus::Frictionless));
  c.open = static_cast<int>(net.count(ContactStatus::Open));
  const SparseMatrix A = equilibrium_matrix(net, slip);
  c.unknowns = static_cast<int>(A.cols());
  c.dofs = static_cast<int>(A.rows());
  const auto t0 = std::chrono::steady_clock::now();
  try {
    c.rank = sparse_rank(A, settings_.rank_tolerance, &c.tolerance);
  } catch (const Error& e) {
    info_ = Info::NumericalIssue;
    message_ = e.what();
    return *this;
  }
  c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  c.h = c.unknowns - c.rank;
  c.k = c.dofs - c.rank;
  c.translations = 3;
  c.free_spins = free_spin_count(net);
  // The trivial mechanisms exist whatever the forces: fewer mechanisms than them means the
  // rank is overestimated (too small a tolerance).
  if (c.k < c.trivial()) {
    info_ = Info::NumericalIssue;
    message_ = "rank " + std::to_string(c.rank) + " leaves fewer mechanisms (" + std::to_string(c.k) +
               ") than the trivial ones (" + std::to_string(c.trivial()) + ")";
    return *this;
  }
  info_ = Info::Success;
  message_.clear();
  return *this;
}

nlohmann::json to_json(const IndeterminacyCounts& c) {
  return {{"active_grains", c.grains},
          {"contacts", {{"sticking", c.sticking}, {"sliding", c.sliding}, {"frictionless", c.frictionless}, {"open", c.open}}},
          {"unknowns", c.unknowns},
          {"dofs", c.dofs},
          {"rank", c.rank},
          {"h", c.h},
          {"k", c.k},
          {"trivial_mechanisms", {{"translations", c.translations}, {"free_spins", c.free_spins}}},
          {"nontrivial_mechanisms", c.nontrivial_mechanisms()},
          {"h_per_grain", c.h_per_grain()},
          {"h_per_dof", c.h_per_dof()},
          {"h_minus_k", c.h - c.k},
          {"unknowns_minus_dofs", c.unknowns - c.dofs},
          {"rank_tolerance", c.tolerance},
          {"seconds", c.seconds}};
}

// --- statuses ---------------------------------------------------------------------------------

StatusList read_statuses(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("cannot open statuses file '" + path + "' (missing file?)");
  StatusList list;
  std::string line;
  std::vector<std::string_view> tok;
  long lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    io_detail::split(line, tok);
    if (tok.empty() || tok[0].front() == '#') continue;
    const std::string where = path + ":" + std::to_string(lineno);
    const std::string_view w = tok[0];
    Vec3 s = Vec3::Zero();
    std::size_t expected = 1;
    ContactStatus st;
    if (w == "sticking") st = ContactStatus::Sticking;
    else if (w == "frictionless") st = ContactStatus::Frictionless;
    else if (w == "open") st = ContactStatus::Open;
    else if (w == "sliding") {
      st = ContactStatus::Sliding;
      if (tok.size() == 4) {
        for (int a = 0; a < 3; ++a) s[a] = io_detail::parse_double(tok[a + 1], where, "slip direction");
        if (!(s.norm() > 0)) throw Error(where + ": zero slip direction");
        s.normalize();
        expected = 4;
      }
    } else {
      throw Error(where + ": unknown contact status '" + std::string(w) +
                  "' (expected sticking, sliding [sx sy sz], frictionless or open)");
    }
    if (tok.size() != expected)
      throw Error(where + ": expected " + (st == ContactStatus::Sliding ? std::string("'sliding' or 'sliding sx sy sz'")
                                                                        : "one word") +
                  ", got " + std::to_string(tok.size()) + " fields");
    list.status.push_back(st);
    list.slip.push_back(s);
  }
  return list;
}

std::vector<Vec3> apply_statuses(Network& net, std::size_t state_contacts, const StatusList& list) {
  if (list.status.size() != state_contacts)
    throw Error("statuses: " + std::to_string(list.status.size()) + " statuses for a state with " +
                std::to_string(state_contacts) + " contacts (one line per contact, State order)");
  std::vector<Vec3> slip(net.contacts.size(), Vec3::Zero());
  for (std::size_t c = 0; c < net.contacts.size(); ++c) {
    NetworkContact& nc = net.contacts[c];
    const auto k = static_cast<std::size_t>(nc.state_index);
    const ContactStatus s = list.status[k];
    const std::string name = "statuses: contact " + std::to_string(k) + " (line of contact " + std::to_string(k + 1) + ")";
    if (s != ContactStatus::Open && nc.status == ContactStatus::Open)
      throw Error(name + " carries no force in the state; it can only be 'open'");
    if (net.frictional && s == ContactStatus::Frictionless)
      throw Error(name + " is 'frictionless' but the material has mu = " + std::to_string(net.material.mu));
    if (!net.frictional && (s == ContactStatus::Sticking || s == ContactStatus::Sliding))
      throw Error(name + " is '" + to_string(s) + "' but the material is frictionless (mu = 0)");
    nc.status = s;
    slip[c] = list.slip[k];
  }
  net.assign_rows();
  return slip;
}

// --- mobilization -------------------------------------------------------------------------------

Mobilization mobilization(const Network& net, int bins) {
  Mobilization m;
  if (bins < 1) throw Error("mobilization: need at least one bin");
  m.edges.resize(static_cast<std::size_t>(bins) + 1);
  for (int b = 0; b <= bins; ++b) m.edges[b] = double(b) / bins;
  m.counts.assign(static_cast<std::size_t>(bins), 0);
  if (!net.frictional) return m;
  const double mu = net.material.mu;
  double mean_fn = 0;
  std::size_t n = 0;
  for (const auto& c : net.contacts)
    if (c.status != ContactStatus::Open) {
      mean_fn += c.fn;
      ++n;
    }
  if (!n) return m;
  mean_fn /= double(n);
  const double scale = 1 / std::sqrt(1 + mu * mu);
  m.min_distance = INFINITY;
  for (const auto& c : net.contacts) {
    if (c.status == ContactStatus::Open) continue;
    const double ft = c.ft.norm();
    const double x = ft / (mu * c.fn);
    ++m.contacts;
    m.mean += x;
    m.max = std::max(m.max, x);
    if (x >= 1 - 1e-6) m.fraction_at_limit += 1;
    if (x > 1 + 1e-9) ++m.above_one;
    const int b = std::clamp(static_cast<int>(x * bins), 0, bins - 1);
    ++m.counts[b];
    const double d = std::max(0.0, mu * c.fn - ft) * scale / mean_fn;
    m.min_distance = std::min(m.min_distance, d);
    m.mean_distance += d;
  }
  m.mean /= double(m.contacts);
  m.fraction_at_limit /= double(m.contacts);
  m.mean_distance /= double(m.contacts);
  return m;
}

nlohmann::json to_json(const Mobilization& m) {
  return {{"contacts", m.contacts},
          {"bin_edges", m.edges},
          {"counts", m.counts},
          {"mean", m.mean},
          {"max", m.max},
          {"above_one", m.above_one},
          {"fraction_at_limit", m.fraction_at_limit},
          {"cone_distance_over_mean_fn", {{"min", m.min_distance}, {"mean", m.mean_distance}}}};
}

}  // namespace qg::statics

// --- distance from the boundary of the admissible set -------------------------------------------

namespace qg::statics {

namespace {

using Vec3d = Eigen::Vector3d;
using Mat3d = Eigen::Matrix3d;

// Smallest t > 0 at which y0 + t w leaves the cone {mu y_0 >= |(y_1, y_2)|} (y0 inside it);
// INFINITY when the ray stays inside. h(t) = mu y_0(t) - |y_t(t)| is concave with h(0) > 0, so
// the exit is the first positive root of mu^2 y_0^2 = |y_t|^2 with y_0 >= 0.
double cone_exit(const Vec3d& y0, const Vec3d& w, double mu) {
  const double a = y0[0], b = w[0];
  const Eigen::Vector2d c(y0[1], y0[2]), e(w[1], w[2]);
  const double m2 = mu * mu;
  const double A = m2 * b * b - e.squaredNorm();
  const double B = m2 * a * b - c.dot(e);  // half the linear coefficient
  const double C = m2 * a * a - c.squaredNorm();
  if (!(C > 0)) return 0;  // on (or outside) the boundary already
  double roots[2];
  int n = 0;
  const double scale = std::max({std::abs(A), std::abs(B), std::abs(C)});
  if (std::abs(A) <= 1e-14 * scale) {
    if (B != 0) roots[n++] = -C / (2 * B);
  } else {
    const double disc = B * B - A * C;
    if (disc >= 0) {
      const double q = -(B + std::copysign(std::sqrt(disc), B));
      roots[n++] = q / A;
      if (q != 0) roots[n++] = C / q;
    }
  }
  double best = INFINITY;
  for (int k = 0; k < n; ++k)
    if (roots[k] > 0 && a + roots[k] * b >= -1e-12 * std::abs(a) && roots[k] < best) best = roots[k];
  return best;
}

// Minimum of a 2 pi-periodic function: a scan of `samples` angles, then golden-section search
// around every sampled local minimum.
template <class F>
double periodic_minimum(F&& f, int samples, double* argmin) {
  const double two_pi = 2 * M_PI;
  const int n = std::max(samples, 8);
  std::vector<double> v(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) v[k] = f(two_pi * k / n);
  double best = INFINITY, best_t = 0;
  for (int k = 0; k < n; ++k) {
    const double prev = v[(k + n - 1) % n], next = v[(k + 1) % n];
    if (!(v[k] <= prev && v[k] <= next) || !std::isfinite(v[k])) continue;
    double lo = two_pi * (k - 1) / n, hi = two_pi * (k + 1) / n;
    const double g = 0.5 * (std::sqrt(5.0) - 1);
    double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    double f1 = f(x1), f2 = f(x2);
    for (int it = 0; it < 80 && hi - lo > 1e-15; ++it) {
      if (f1 <= f2) {
        hi = x2; x2 = x1; f2 = f1; x1 = hi - g * (hi - lo); f1 = f(x1);
      } else {
        lo = x1; x1 = x2; f1 = f2; x2 = lo + g * (hi - lo); f2 = f(x2);
      }
    }
    const double t = f1 <= f2 ? x1 : x2, ft = std::min(f1, f2);
    const double cand = std::min(ft, v[k]);
    if (cand < best) {
      best = cand;
      best_t = ft <= v[k] ? t : two_pi * k / n;
    }
  }
  if (argmin) *argmin = best_t;
  return best;
}

}  // namespace

double cone_boundary_distance(const Vec3d& y0, const Mat3d& P, int unknowns, double mu, double tol, int samples,
                              Vec3d* target, int* block_rank) {
  Vec3d p = Vec3d::Zero();
  double dist = INFINITY;
  int rank = 0;
  if (unknowns == 1) {
    const double lam = P(0, 0);
    rank = lam > tol ? 1 : 0;
    if (rank) dist = std::max(0.0, y0[0]) / std::sqrt(lam);
    p.setZero();
  } else {
    Eigen::SelfAdjointEigenSolver<Mat3d> es(0.5 * (P + P.transpose()));
    const Vec3d lam = es.eigenvalues();  // ascending
    const Mat3d V = es.eigenvectors();
    for (int k = 0; k < 3; ++k) rank += lam[k] > tol;
    const double inside = mu * y0[0] - std::hypot(y0[1], y0[2]);
    if (rank > 0 && !(inside > 0)) {
      dist = 0;
      p = y0;
    } else if (rank == 3) {
      // Boundary = union of the rays t u(phi), t >= 0, u = (1, mu cos phi, mu sin phi); on each,
      // the closest point in the metric W = P^-1 is t* = max(0, u.W y0 / u.W u).
      const Mat3d W = V * lam.cwiseInverse().asDiagonal() * V.transpose();
      const Vec3d Wy = W * y0;
      auto point = [&](double phi) {
        const Vec3d u(1, mu * std::cos(phi), mu * std::sin(phi));
        const double t = std::max(0.0, u.dot(Wy) / u.dot(W * u));
        return Vec3d(t * u);
      };
      auto value = [&](double phi) {
        const Vec3d e = point(phi) - y0;
        return e.dot(W * e);
      };
      double phi = 0;
      dist = std::sqrt(std::max(0.0, periodic_minimum(value, samples, &phi)));
      p = point(phi);
    } else if (rank == 2) {
      const Vec3d v1 = V.col(1), v2 = V.col(2);
      auto dir = [&](double psi) { return Vec3d(std::cos(psi) * v1 + std::sin(psi) * v2); };
      auto value = [&](double psi) -> double {
        const double t = cone_exit(y0, dir(psi), mu);
        if (!std::isfinite(t)) return INFINITY;
        const double c = std::cos(psi), s = std::sin(psi);
        return t * std::sqrt(c * c / lam[1] + s * s / lam[2]);
      };
      double psi = 0;
      dist = periodic_minimum(value, samples, &psi);
      if (std::isfinite(dist)) p = y0 + cone_exit(y0, dir(psi), mu) * dir(psi);
    } else if (rank == 1) {
      const Vec3d v = V.col(2);
      const double tp = cone_exit(y0, v, mu), tm = cone_exit(y0, -v, mu);
      const double t = std::min(tp, tm);
      if (std::isfinite(t)) {
        dist = t / std::sqrt(lam[2]);
        p = y0 + (tp <= tm ? t : -t) * v;
      }
    }
  }
  if (target) *target = p;
  if (block_rank) *block_rank = rank;
  return dist;
}

// The factorization kept for minimizing_self_stress: the weighted A (dofs x unknowns), the
// column permutation E of A^T, and R11 (and its transpose L) of the squeezed R.
struct AdmissibleBoundaryDistance::Factor {
  SparseMatrix Aw;                    // weighted equilibrium matrix, dofs x unknowns
  std::vector<double> weight;         // per unknown
  std::vector<int> perm;              // the DOF of live column k of R (k < r)
  std::vector<int> pos;               // inverse of perm restricted to k < r, -1 otherwise
  SparseMatrix R11, L;                // R(:, live): r x r upper triangular, and its transpose
  std::vector<int> contact_unknown;   // per network contact: first unknown (-1 open)
  int r = 0;
  // What minimizing_self_stress needs of the network.
  int rows = 0;                       // rows of G
  double mu = 0;
  std::vector<int> row;               // per network contact
  std::vector<ContactStatus> status;  // per network contact
  std::vector<Eigen::Vector2d> slip_t;// per network contact: slip direction in (t1, t2) (sliding)
  std::vector<Vec3d> y0;              // per result entry: f0_c in weighted unknowns

  // P x = x - A^T E_1 R11^-1 R11^-T E_1^T A x: x's component in the null space of A (self-stresses).
  Eigen::VectorXd project(const Eigen::VectorXd& x) const {
    const Eigen::VectorXd Ax = Aw * x;
    Eigen::VectorXd g = Eigen::VectorXd::Zero(r);
    for (int i = 0; i < static_cast<int>(pos.size()); ++i)
      if (pos[i] >= 0) g[pos[i]] = Ax[i];
    const Eigen::VectorXd xx = L.triangularView<Eigen::Lower>().solve(g);
    const Eigen::VectorXd yy = R11.triangularView<Eigen::Upper>().solve(xx);
    Eigen::VectorXd w = Eigen::VectorXd::Zero(Aw.rows());
    for (int q = 0; q < r; ++q) w[perm[q]] = yy[q];
    return x - Eigen::VectorXd(Aw.transpose() * w);
  }
};

AdmissibleBoundaryDistance::~AdmissibleBoundaryDistance() { delete factor_; }

AdmissibleBoundaryDistance& AdmissibleBoundaryDistance::compute(const Network& net, const std::vector<Vec3>& slip) {
  info_ = Info::NotComputed;
  result_ = {};
  delete factor_;
  factor_ = new Factor;
  Factor& F = *factor_;
  BoundaryDistanceResult& res = result_;
  const double mu = net.material.mu;
  const double wslide = std::sqrt(1 + mu * mu);
  const UnknownLayout u = unknown_layout(net);
  F.contact_unknown = u.first;
  F.rows = net.rows;
  F.mu = mu;
  F.row.resize(net.contacts.size());
  F.status.resize(net.contacts.size());
  F.slip_t.assign(net.contacts.size(), Eigen::Vector2d::Zero());
  for (std::size_t c = 0; c < net.contacts.size(); ++c) {
    const NetworkContact& nc = net.contacts[c];
    F.row[c] = nc.row;
    F.status[c] = nc.status;
    if (nc.status == ContactStatus::Sliding) {
      const Vec3 sd = slip_direction(net, static_cast<int>(c), slip);
      F.slip_t[c] = Eigen::Vector2d(sd.dot(nc.t1), sd.dot(nc.t2));
    }
  }
  F.weight.assign(static_cast<std::size_t>(u.size), 1.0);
  for (std::size_t c = 0; c < net.contacts.size(); ++c)
    if (net.contacts[c].status == ContactStatus::Sliding) F.weight[u.first[c]] = wslide;
  // Column scaling by 1/weight: A x = A W^-1 (W x), y = W x the weighted unknowns.
  F.Aw = equilibrium_matrix(net, slip);
  for (int col = 0; col < F.Aw.outerSize(); ++col)
    for (SparseMatrix::InnerIterator it(F.Aw, col); it; ++it) it.valueRef() /= F.weight[col];
  const int m = static_cast<int>(F.Aw.rows()), n = static_cast<int>(F.Aw.cols());

  // Mean normal force and a^2 P.
  std::size_t carrying = 0;
  double sum_fr = 0;
  for (const auto& c : net.contacts)
    if (c.status != ContactStatus::Open) {
      res.mean_fn += c.fn;
      ++carrying;
      sum_fr += c.fn * c.dist;
    }
  if (carrying) res.mean_fn /= double(carrying);
  if (net.volume > 0) res.a2p = net.mean_diameter * net.mean_diameter * sum_fr / (3 * net.volume);

  // QR of A^T (unknowns x dofs), its columns (the DOFs) in a fill-reducing order of A A^T from
  // CAMD with the strain DOFs constrained last: every contact touches them, and a strain column
  // early in R would put most of R in every contact's reach.
  const auto t0 = std::chrono::steady_clock::now();
  CholmodCommon common;
  std::vector<SuiteSparse_long> order(static_cast<std::size_t>(m));
  for (int i = 0; i < m; ++i) order[i] = i;
  if (m > 0 && n > 0) {
    LongSparse Al(F.Aw);
    Al.makeCompressed();
    cholmod_sparse Av = view(Al);
    std::vector<SuiteSparse_long> cmember(static_cast<std::size_t>(m), 0);
    for (int i = net.dofs.grain_dofs(); i < m; ++i) cmember[i] = 1;
    if (!cholmod_l_camd(&Av, nullptr, 0, cmember.data(), order.data(), &common.cc)) {
      info_ = Info::NumericalIssue;
      message_ = "CAMD ordering failed (CHOLMOD status " + std::to_string(common.cc.status) + ")";
      return *this;
    }
  }
  std::vector<int> inv_order(static_cast<std::size_t>(m));
  for (int k = 0; k < m; ++k) inv_order[order[k]] = k;
  std::vector<Eigen::Triplet<double>> tat;
  tat.reserve(static_cast<std::size_t>(F.Aw.nonZeros()));
  for (int col = 0; col < F.Aw.outerSize(); ++col)
    for (SparseMatrix::InnerIterator it(F.Aw, col); it; ++it) tat.emplace_back(col, inv_order[it.row()], it.value());
  SparseMatrix Atp(n, m);
  Atp.setFromTriplets(tat.begin(), tat.end());
  LongSparse At(Atp);
  At.makeCompressed();
  cholmod_sparse Ac = view(At);
  cholmod_sparse* R = nullptr;
  SuiteSparse_long* E = nullptr;
  const SuiteSparse_long rank =
      n == 0 || m == 0 ? 0
                       : SuiteSparseQR<double>(SPQR_ORDERING_FIXED,
                                               settings_.rank_tolerance < 0 ? SPQR_DEFAULT_TOL : settings_.rank_tolerance,
                                               0, &Ac, &R, &E, &common.cc);
  if (rank < 0 || common.cc.status < CHOLMOD_OK) {
    if (R) cholmod_l_free_sparse(&R, &common.cc);
    if (E) cholmod_l_free(static_cast<size_t>(m), sizeof(SuiteSparse_long), E, &common.cc);
    info_ = Info::NumericalIssue;
    message_ = "SuiteSparseQR failed (CHOLMOD status " + std::to_string(common.cc.status) + ")";
    return *this;
  }
  F.r = static_cast<int>(rank);
  res.rank = F.r;
  res.h = n - F.r;
  // R (r x m) is in staircase form: the live (pivot) column of row k is the first column whose
  // last non-zero is in row k; the other columns are dead (dependent within the tolerance).
  // R11 = R(:, live) is upper triangular with a non-zero diagonal and A^T E_live = Q R11, so
  // Q1 = A^T E_live R11^-1 (E_live: the DOFs of the live columns).
  F.perm.clear();
  F.pos.assign(static_cast<std::size_t>(m), -1);
  std::vector<Eigen::Triplet<double>> trip;
  bool squeezed = true;
  if (R) {
    const auto* Rp = static_cast<const SuiteSparse_long*>(R->p);
    const auto* Ri = static_cast<const SuiteSparse_long*>(R->i);
    const auto* Rx = static_cast<const double*>(R->x);
    for (int j = 0; j < m && squeezed; ++j) {
      SuiteSparse_long bottom = -1;
      double diag = 0;
      for (SuiteSparse_long p = Rp[j]; p < Rp[j + 1]; ++p)
        if (Rx[p] != 0 && Ri[p] > bottom) {
          bottom = Ri[p];
          diag = Rx[p];
        }
      const int live = static_cast<int>(F.perm.size());
      if (bottom < live) continue;  // dead column
      if (bottom > live || live >= F.r) {
        squeezed = false;
        break;
      }
      const int dof = static_cast<int>(order[E ? E[j] : j]);
      F.pos[dof] = live;
      F.perm.push_back(dof);
      if (diag == 0) squeezed = false;
      for (SuiteSparse_long p = Rp[j]; p < Rp[j + 1]; ++p)
        if (Rx[p] != 0) trip.emplace_back(static_cast<int>(Ri[p]), live, Rx[p]);
    }
    if (static_cast<int>(F.perm.size()) != F.r) squeezed = false;
  }
  if (R) cholmod_l_free_sparse(&R, &common.cc);
  if (E) cholmod_l_free(static_cast<size_t>(m), sizeof(SuiteSparse_long), E, &common.cc);
  if (!squeezed) {
    info_ = Info::NumericalIssue;
    message_ = "SuiteSparseQR's R is not in staircase form with " + std::to_string(F.r) + " pivots";
    return *this;
  }
  F.R11.resize(F.r, F.r);
  F.R11.setFromTriplets(trip.begin(), trip.end());
  F.L = SparseMatrix(F.R11.transpose());
  res.seconds_qr = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // Diagonal blocks: X = L^-1 (E_1^T A e_J) by Gilbert-Peierls, P_cc = I - X^T X.
  const auto t1 = std::chrono::steady_clock::now();
  const int r = F.r;
  const int* Lp = F.L.outerIndexPtr();
  const int* Li = F.L.innerIndexPtr();
  const double* Lx = F.L.valuePtr();
  std::vector<double> diag(static_cast<std::size_t>(r));
  for (int j = 0; j < r; ++j) {
    diag[j] = 0;
    for (int p = Lp[j]; p < Lp[j + 1]; ++p)
      if (Li[p] == j) diag[j] = Lx[p];
  }
  std::vector<double> x(3 * static_cast<std::size_t>(r), 0.0);
  std::vector<int> mark(static_cast<std::size_t>(r), -1), stack, pstack, post;
  stack.reserve(1024);
  pstack.reserve(1024);
  post.reserve(1024);
  const double block_tol = settings_.block_tolerance;
  std::size_t reach_total = 0;
  res.distance = INFINITY;
  res.cone_distance = INFINITY;
  // f0_c in weighted unknowns and the per-contact cone distance of every force-carrying contact;
  // then the exact r_c in increasing order of the cone distance, which bounds it from below:
  // once the cone distance reaches the best r_c so far, no later contact can beat it (exact
  // minimum; settings_.all_contacts evaluates every contact anyway).
  std::vector<std::pair<double, int>> queue;
  std::vector<Vec3d> y0s(net.contacts.size(), Vec3d::Zero());
  for (std::size_t c = 0; c < net.contacts.size(); ++c) {
    const NetworkContact& nc = net.contacts[c];
    if (nc.status == ContactStatus::Open) continue;
    Vec3d y = Vec3d::Zero();
    if (nc.status == ContactStatus::Sticking) y = Vec3d(nc.fn, nc.ft.dot(nc.t1), nc.ft.dot(nc.t2));
    else y[0] = F.weight[u.first[c]] * nc.fn;
    y0s[c] = y;
    const double cone = nc.status == ContactStatus::Sticking ? std::max(0.0, mu * y[0] - std::hypot(y[1], y[2])) / wslide
                                                             : std::max(0.0, y[0]);
    queue.emplace_back(cone, static_cast<int>(c));
    if (cone < res.cone_distance) {
      res.cone_distance = cone;
      res.cone_contact = static_cast<int>(c);
    }
  }
  std::sort(queue.begin(), queue.end());
  res.carrying = static_cast<int>(queue.size());
  for (const auto& [cone, ci] : queue) {
    if (!settings_.all_contacts && cone >= res.distance) break;
    const auto c = static_cast<std::size_t>(ci);
    const NetworkContact& nc = net.contacts[c];
    const int first = u.first[c];
    const int k = nc.status == ContactStatus::Sticking ? 3 : 1;
    // Reach of the contact's DOFs in the graph of L (topological order = reverse postorder).
    post.clear();
    const int id = static_cast<int>(c);
    for (int a = 0; a < k; ++a)
      for (SparseMatrix::InnerIterator it(F.Aw, first + a); it; ++it) {
        const int s = F.pos[it.row()];
        if (s < 0) continue;
        x[3 * static_cast<std::size_t>(s) + a] += it.value();
        if (mark[s] == id) continue;
        stack.assign(1, s);
        pstack.assign(1, Lp[s]);
        mark[s] = id;
        while (!stack.empty()) {
          const int j = stack.back();
          int& p = pstack.back();
          bool pushed = false;
          for (; p < Lp[j + 1]; ++p) {
            const int i = Li[p];
            if (i == j || mark[i] == id) continue;
            mark[i] = id;
            ++p;
            stack.push_back(i);
            pstack.push_back(Lp[i]);
            pushed = true;
            break;
          }
          if (!pushed) {
            post.push_back(j);
            stack.pop_back();
            pstack.pop_back();
          }
        }
      }
    reach_total += post.size();
    Mat3d XtX = Mat3d::Zero();
    for (auto it = post.rbegin(); it != post.rend(); ++it) {
      const int j = *it;
      double* xj = &x[3 * static_cast<std::size_t>(j)];
      for (int a = 0; a < k; ++a) xj[a] /= diag[j];
      for (int p = Lp[j]; p < Lp[j + 1]; ++p) {
        const int i = Li[p];
        if (i == j) continue;
        double* xi = &x[3 * static_cast<std::size_t>(i)];
        for (int a = 0; a < k; ++a) xi[a] -= Lx[p] * xj[a];
      }
      for (int a = 0; a < k; ++a)
        for (int b = 0; b < k; ++b) XtX(a, b) += xj[a] * xj[b];
    }
    for (int j : post)
      for (int a = 0; a < 3; ++a) x[3 * static_cast<std::size_t>(j) + a] = 0;
    Mat3d P = Mat3d::Zero();
    P.topLeftCorner(k, k) = Mat3d::Identity().topLeftCorner(k, k) - XtX.topLeftCorner(k, k);
    const Vec3d y0 = y0s[c];
    ContactBoundaryDistance cd;
    cd.contact = id;
    cd.unknowns = k;
    cd.trace = P.trace();
    cd.distance = cone_boundary_distance(y0, P, k, mu, block_tol, settings_.angle_samples, &cd.target, &cd.block_rank);
    cd.cone_distance = cone;
    res.trace_sum += cd.trace;
    if (cd.block_rank == 0) ++res.determined;
    if (cd.distance < res.distance) {
      res.distance = cd.distance;
      res.argmin = static_cast<int>(res.contacts.size());
    }
    res.contacts.push_back(cd);
    F.y0.push_back(y0);
    if (settings_.keep_blocks) res.blocks.push_back(P);
  }
  res.seconds_blocks = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  res.factor_nonzeros = static_cast<long>(F.L.nonZeros());
  res.mean_reach = res.contacts.empty() ? 0 : double(reach_total) / double(res.contacts.size());
  info_ = Info::Success;
  message_.clear();
  return *this;
}

Eigen::VectorXd AdmissibleBoundaryDistance::minimizing_self_stress(int k) const {
  if (!factor_ || info_ != Info::Success) throw Error("minimizing_self_stress: nothing computed");
  const ContactBoundaryDistance& cd = result_.contacts.at(static_cast<std::size_t>(k));
  const Factor& F = *factor_;
  const int n = static_cast<int>(F.Aw.cols());
  Eigen::VectorXd z = Eigen::VectorXd::Zero(n);
  if (cd.block_rank == 0 || !std::isfinite(cd.distance)) return Eigen::VectorXd();
  // Rebuild P_cc and its pseudo-inverse, z = E_c W (p - y0).
  const int first = F.contact_unknown[cd.contact];
  const int kk = cd.unknowns;
  Eigen::VectorXd e = Eigen::VectorXd::Zero(n);
  Mat3d Pc = Mat3d::Zero();
  for (int a = 0; a < kk; ++a) {
    e.setZero();
    e[first + a] = 1;
    const Eigen::VectorXd col = F.project(e);  // P e
    for (int b = 0; b < kk; ++b) Pc(b, a) = col[first + b];
  }
  Eigen::SelfAdjointEigenSolver<Mat3d> es(0.5 * (Pc + Pc.transpose()));
  Mat3d Wp = Mat3d::Zero();
  for (int a = 0; a < 3; ++a)
    if (es.eigenvalues()[a] > settings_.block_tolerance)
      Wp += es.eigenvectors().col(a) * es.eigenvectors().col(a).transpose() / es.eigenvalues()[a];
  Vec3d v = cd.target - F.y0.at(static_cast<std::size_t>(k));
  for (int a = kk; a < 3; ++a) v[a] = 0;
  const Vec3d zc = Wp * v;
  for (int a = 0; a < kk; ++a) z[first + a] = zc[a];
  const Eigen::VectorXd dy = F.project(z);  // d = P z
  // Weighted unknowns -> contact forces in G's rows.
  Eigen::VectorXd d = Eigen::VectorXd::Zero(F.rows);
  for (std::size_t c = 0; c < F.contact_unknown.size(); ++c) {
    const int uf = F.contact_unknown[c];
    if (uf < 0) continue;
    const int row = F.row[c];
    switch (F.status[c]) {
      case ContactStatus::Sticking:
        for (int a = 0; a < 3; ++a) d[row + a] = dy[uf + a];
        break;
      case ContactStatus::Frictionless: d[row] = dy[uf]; break;
      case ContactStatus::Sliding: {
        const double fn = dy[uf] / F.weight[uf];
        d[row] = fn;
        d[row + 1] = fn * F.mu * F.slip_t[c][0];
        d[row + 2] = fn * F.mu * F.slip_t[c][1];
        break;
      }
      case ContactStatus::Open: break;
    }
  }
  return d;
}

nlohmann::json to_json(const BoundaryDistanceResult& r) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json("inf"); };
  nlohmann::json j{{"rank", r.rank},
                   {"h", r.h},
                   {"contacts", r.carrying},
                   {"evaluated_contacts", r.contacts.size()},
                   {"determined_contacts", r.determined},
                   {"trace_sum", r.trace_sum},
                   {"mean_fn", r.mean_fn},
                   {"a2P", r.a2p},
                   {"distance", num(r.distance)},
                   {"distance_over_mean_fn", num(r.distance / r.mean_fn)},
                   {"distance_over_a2P", num(r.distance / r.a2p)},
                   {"cone_distance", num(r.cone_distance)},
                   {"cone_distance_over_mean_fn", num(r.cone_distance / r.mean_fn)},
                   {"seconds_qr", r.seconds_qr},
                   {"factor_nonzeros", r.factor_nonzeros},
                   {"mean_reach", r.mean_reach},
                   {"seconds_blocks", r.seconds_blocks}};
  if (r.argmin >= 0) {
    const auto& c = r.contacts[r.argmin];
    j["argmin"] = {{"network_contact", c.contact}, {"unknowns", c.unknowns}, {"block_rank", c.block_rank},
                   {"trace", c.trace}, {"cone_distance_over_mean_fn", c.cone_distance / r.mean_fn}};
  }
  if (r.cone_contact >= 0 && !r.contacts.empty() && r.contacts[0].contact == r.cone_contact)
    j["cone_argmin"] = {{"network_contact", r.cone_contact},
                        {"distance_over_mean_fn", num(r.contacts[0].distance / r.mean_fn)}};
  // Ratio exact / per-contact over the contacts where both are finite and the latter > 0.
  std::vector<double> ratio, dist;
  for (const auto& c : r.contacts) {
    if (std::isfinite(c.distance)) dist.push_back(c.distance / r.mean_fn);
    if (std::isfinite(c.distance) && c.cone_distance > 0) ratio.push_back(c.distance / c.cone_distance);
  }
  auto stats = [](std::vector<double>& v) {
    if (v.empty()) return nlohmann::json(nullptr);
    std::sort(v.begin(), v.end());
    double mean = 0;
    for (double x : v) mean += x;
    return nlohmann::json{{"min", v.front()}, {"median", v[v.size() / 2]}, {"mean", mean / double(v.size())},
                          {"max", v.back()}};
  };
  j["per_contact_distance_over_mean_fn"] = stats(dist);
  j["exact_over_cone_distance"] = stats(ratio);
  return j;
}

}  // namespace qg::statics
