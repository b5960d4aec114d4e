// Distance of the stored forces from the boundary of the admissible force set
// (AdmissibleBoundaryDistance, indeterminacy.hpp): the rank-revealing QR of the weighted A^T with
// the strain DOFs ordered last, the diagonal blocks P_cc of the self-stress projector by sparse
// triangular solves, the per-contact cone problems, and the minimizing self-stress.
#include "quasigran/statics/indeterminacy.hpp"

#include "sparse_reach.hpp"
#include "suitesparse.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>

namespace qg::statics {

namespace {
using Vec3d = Eigen::Vector3d;
using Mat3d = Eigen::Matrix3d;
}  // namespace

// The factorization kept for minimizing_self_stress: the weighted A (dofs x unknowns), the
// column permutation E of A^T, and R11 (and its transpose L) of the squeezed R.
struct detail::BoundaryFactor {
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

namespace {

using detail::BoundaryFactor;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// F's copy of the network (rows, statuses, slip directions in the contact frames), the
// force-norm weights of the unknowns (sqrt(1 + mu^2) for a sliding fn, else 1), and
// Aw = A W^-1, so that A x = Aw y with y = W x the weighted unknowns.
void weigh_network(const Network& net, const std::vector<Vec3>& slip, const UnknownLayout& u, BoundaryFactor& F) {
  const double mu = net.material.mu;
  const double wslide = std::sqrt(1 + mu * mu);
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
  F.Aw = equilibrium_matrix(net, slip);
  for (int col = 0; col < F.Aw.outerSize(); ++col)
    for (SparseMatrix::InnerIterator it(F.Aw, col); it; ++it) it.valueRef() /= F.weight[col];
}

// Mean normal force and a^2 P (mean diameter squared times the mean contact pressure).
void force_scales(const Network& net, BoundaryDistanceResult& res) {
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
}

// A fill-reducing order of the DOFs (of A A^T, by CAMD) with the strain DOFs constrained last:
// every contact touches them, and a strain column early in R would put most of R in every
// contact's reach. False (message set) when CAMD fails.
bool strain_last_order(const SparseMatrix& Aw, int grain_dofs, detail::CholmodCommon& common,
                       std::vector<SuiteSparse_long>& order, std::string& message) {
  const int m = static_cast<int>(Aw.rows()), n = static_cast<int>(Aw.cols());
  order.resize(static_cast<std::size_t>(m));
  for (int i = 0; i < m; ++i) order[i] = i;
  if (m == 0 || n == 0) return true;
  detail::LongSparse Al(Aw);
  Al.makeCompressed();
  cholmod_sparse Av = detail::cholmod_view(Al);
  std::vector<SuiteSparse_long> cmember(static_cast<std::size_t>(m), 0);
  for (int i = grain_dofs; i < m; ++i) cmember[i] = 1;
  if (cholmod_l_camd(&Av, nullptr, 0, cmember.data(), order.data(), common.get())) return true;
  message = "CAMD ordering failed (CHOLMOD status " + std::to_string((*common).status) + ")";
  return false;
}

// From SuiteSparseQR's R (r x m, staircase form): the live (pivot) column of row k is the first
// column whose last non-zero is in row k; the other columns are dead (dependent within the
// tolerance). R11 = R(:, live) is upper triangular with a non-zero diagonal and A^T E_live =
// Q R11, so Q1 = A^T E_live R11^-1 (E_live: the DOFs of the live columns). Sets F.perm, F.pos,
// F.R11 and F.L; false when R is not in that form.
bool squeeze(const cholmod_sparse* R, const SuiteSparse_long* E, const std::vector<SuiteSparse_long>& order, int m,
             BoundaryFactor& F) {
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
  if (!squeezed) return false;
  F.R11.resize(F.r, F.r);
  F.R11.setFromTriplets(trip.begin(), trip.end());
  F.L = SparseMatrix(F.R11.transpose());
  return true;
}

// QR of A^T (unknowns x dofs, its columns in `order`, fixed): F.r and the squeezed R11.
// False (message set) when SuiteSparseQR fails or its R is not squeezed.
bool factor_transpose(BoundaryFactor& F, const std::vector<SuiteSparse_long>& order, double tol,
                      detail::CholmodCommon& common, std::string& message) {
  const int m = static_cast<int>(F.Aw.rows()), n = static_cast<int>(F.Aw.cols());
  std::vector<int> inv_order(static_cast<std::size_t>(m));
  for (int k = 0; k < m; ++k) inv_order[order[k]] = k;
  std::vector<Eigen::Triplet<double>> tat;
  tat.reserve(static_cast<std::size_t>(F.Aw.nonZeros()));
  for (int col = 0; col < F.Aw.outerSize(); ++col)
    for (SparseMatrix::InnerIterator it(F.Aw, col); it; ++it) tat.emplace_back(col, inv_order[it.row()], it.value());
  SparseMatrix Atp(n, m);
  Atp.setFromTriplets(tat.begin(), tat.end());
  detail::LongSparse At(Atp);
  At.makeCompressed();
  cholmod_sparse Ac = detail::cholmod_view(At);
  F.r = 0;
  if (n > 0 && m > 0) {
    const detail::SpqrFactor qr(SPQR_ORDERING_FIXED, tol < 0 ? SPQR_DEFAULT_TOL : tol, Ac, common);
    if (qr.failed()) {
      message = "SuiteSparseQR failed (CHOLMOD status " + std::to_string((*common).status) + ")";
      return false;
    }
    F.r = static_cast<int>(qr.rank());
    if (squeeze(qr.R(), qr.E(), order, m, F)) return true;
  } else if (squeeze(nullptr, nullptr, order, m, F)) {
    return true;
  }
  message = "SuiteSparseQR's R is not in staircase form with " + std::to_string(F.r) + " pivots";
  return false;
}

// f0_c in weighted unknowns (into y0s) and the per-contact cone distance of every
// force-carrying contact (a lower bound on its r_c), sorted increasing; res.cone_distance and
// res.cone_contact get the smallest.
std::vector<std::pair<double, int>> cone_queue(const Network& net, const UnknownLayout& u, const BoundaryFactor& F,
                                               std::vector<Vec3d>& y0s, BoundaryDistanceResult& res) {
  const double mu = net.material.mu;
  const double wslide = std::sqrt(1 + mu * mu);
  std::vector<std::pair<double, int>> queue;
  y0s.assign(net.contacts.size(), Vec3d::Zero());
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
  return queue;
}

// P_cc = I - X^T X with X = L^-1 (E_1^T A e_J), J the k unknowns of the contact from `first`.
Mat3d projector_block(const BoundaryFactor& F, int first, int k, detail::SparseTriangularGram& solver) {
  solver.begin();
  for (int a = 0; a < k; ++a)
    for (SparseMatrix::InnerIterator it(F.Aw, first + a); it; ++it) {
      const int s = F.pos[it.row()];
      if (s >= 0) solver.add(s, a, it.value());
    }
  const Mat3d XtX = solver.solve_gram(k);
  Mat3d P = Mat3d::Zero();
  P.topLeftCorner(k, k) = Mat3d::Identity().topLeftCorner(k, k) - XtX.topLeftCorner(k, k);
  return P;
}

}  // namespace

AdmissibleBoundaryDistance::AdmissibleBoundaryDistance() = default;
AdmissibleBoundaryDistance::AdmissibleBoundaryDistance(const BoundaryDistanceSettings& s) : settings_(s) {}
AdmissibleBoundaryDistance::~AdmissibleBoundaryDistance() = default;

AdmissibleBoundaryDistance& AdmissibleBoundaryDistance::compute(const Network& net, const std::vector<Vec3>& slip) {
  info_ = SolverInfo{};
  result_ = {};
  factor_ = std::make_unique<BoundaryFactor>();
  BoundaryFactor& F = *factor_;
  BoundaryDistanceResult& res = result_;
  const UnknownLayout u = unknown_layout(net);
  weigh_network(net, slip, u, F);
  force_scales(net, res);

  const auto t0 = std::chrono::steady_clock::now();
  if (settings_.progress) settings_.progress(Progress{"boundary distance: QR", 0, 1, 0, 0});
  detail::CholmodCommon common;
  std::vector<SuiteSparse_long> order;
  if (!strain_last_order(F.Aw, net.dofs.grain_dofs(), common, order, info_.message) ||
      !factor_transpose(F, order, settings_.rank_tolerance, common, info_.message)) {
    info_.status = Status::NumericalIssue;
    info_.seconds = seconds_since(t0);
    return *this;
  }
  res.rank = F.r;
  res.h = static_cast<int>(F.Aw.cols()) - F.r;
  res.seconds_qr = seconds_since(t0);

  // The exact r_c in increasing order of the cone distance, which bounds it from below: once the
  // cone distance reaches the best r_c so far, no later contact can beat it (exact minimum;
  // settings_.all_contacts evaluates every contact anyway).
  const auto t1 = std::chrono::steady_clock::now();
  detail::SparseTriangularGram solver(F.L);
  std::size_t reach_total = 0;
  res.distance = INFINITY;
  res.cone_distance = INFINITY;
  std::vector<Vec3d> y0s;
  const std::vector<std::pair<double, int>> queue = cone_queue(net, u, F, y0s, res);
  res.carrying = static_cast<int>(queue.size());
  for (const auto& [cone, ci] : queue) {
    if (!settings_.all_contacts && cone >= res.distance) break;
    const auto c = static_cast<std::size_t>(ci);
    const int k = net.contacts[c].status == ContactStatus::Sticking ? 3 : 1;
    const Mat3d P = projector_block(F, u.first[c], k, solver);
    reach_total += solver.reach();
    ContactBoundaryDistance cd;
    cd.contact = ci;
    cd.unknowns = k;
    cd.trace = P.trace();
    cd.distance = cone_boundary_distance(y0s[c], P, k, net.material.mu, settings_.block_tolerance,
                                         settings_.angle_samples, &cd.target, &cd.block_rank);
    cd.cone_distance = cone;
    res.trace_sum += cd.trace;
    if (cd.block_rank == 0) ++res.determined;
    if (cd.distance < res.distance) {
      res.distance = cd.distance;
      res.argmin = static_cast<int>(res.contacts.size());
    }
    res.contacts.push_back(cd);
    F.y0.push_back(y0s[c]);
    if (settings_.keep_blocks) res.blocks.push_back(P);
    if (settings_.progress)
      settings_.progress(Progress{"boundary distance: contacts", static_cast<long>(res.contacts.size()),
                                  res.carrying, res.distance, seconds_since(t0)});
  }
  res.seconds_blocks = seconds_since(t1);
  res.factor_nonzeros = static_cast<long>(F.L.nonZeros());
  res.mean_reach = res.contacts.empty() ? 0 : double(reach_total) / double(res.contacts.size());
  info_ = {Status::Success,
           "evaluated " + std::to_string(res.contacts.size()) + " of " + std::to_string(res.carrying) + " contacts",
           static_cast<long>(res.contacts.size()), seconds_since(t0)};
  return *this;
}

Eigen::VectorXd AdmissibleBoundaryDistance::minimizing_self_stress(int k) const {
  if (!factor_ || !info_.ok()) throw Error("minimizing_self_stress: nothing computed");
  const ContactBoundaryDistance& cd = result_.contacts.at(static_cast<std::size_t>(k));
  const BoundaryFactor& F = *factor_;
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
