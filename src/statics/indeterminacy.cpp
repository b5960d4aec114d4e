#include "quasigran/statics/indeterminacy.hpp"

#include "quasigran/io/state_io.hpp"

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
