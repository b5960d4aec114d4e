// Force-indeterminacy counts (indeterminacy.hpp): the rank of the equilibrium matrix by
// SuiteSparseQR, the self-stress and mechanism dimensions h and k, and the trivial mechanisms.
#include "quasigran/statics/indeterminacy.hpp"

#include "suitesparse.hpp"

#include <algorithm>
#include <chrono>

namespace qg::statics {

int sparse_rank(const SparseMatrix& M, double tol, double* used_tol) {
  if (M.rows() == 0 || M.cols() == 0) {
    if (used_tol) *used_tol = 0;
    return 0;
  }
  // QR of the tall orientation: fewer columns, less fill in R; the rank is the same.
  detail::LongSparse L = M.rows() >= M.cols() ? detail::LongSparse(M) : detail::LongSparse(M.transpose());
  L.makeCompressed();
  cholmod_sparse A = detail::cholmod_view(L);
  detail::CholmodCommon common;
  const detail::SpqrFactor qr(SPQR_ORDERING_DEFAULT, tol < 0 ? SPQR_DEFAULT_TOL : tol, A, common);
  if (qr.failed())
    throw Error("indeterminacy: SuiteSparseQR failed (CHOLMOD status " + std::to_string((*common).status) + ")");
  if (used_tol) *used_tol = (*common).SPQR_tol_used;
  return static_cast<int>(qr.rank());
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
  info_ = SolverInfo{};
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
  if (settings_.progress) settings_.progress(Progress{"rank", 0, 1, 0, 0});
  try {
    c.rank = sparse_rank(A, settings_.rank_tolerance, &c.tolerance);
  } catch (const Error& e) {
    info_ = {Status::NumericalIssue, e.what(), 0,
             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()};
    return *this;
  }
  c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  info_.seconds = c.seconds;
  if (settings_.progress) settings_.progress(Progress{"rank", 1, 1, double(c.rank), c.seconds});
  c.h = c.unknowns - c.rank;
  c.k = c.dofs - c.rank;
  c.translations = 3;
  c.free_spins = free_spin_count(net);
  // The trivial mechanisms exist whatever the forces: fewer mechanisms than them means the
  // rank is overestimated (too small a tolerance).
  if (c.k < c.trivial()) {
    info_.status = Status::NumericalIssue;
    info_.message = "rank " + std::to_string(c.rank) + " leaves fewer mechanisms (" + std::to_string(c.k) +
               ") than the trivial ones (" + std::to_string(c.trivial()) + ")";
    return *this;
  }
  info_.status = Status::Success;
  info_.message = "rank " + std::to_string(c.rank) + " of " + std::to_string(c.dofs) + " x " +
                  std::to_string(c.unknowns);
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

}  // namespace qg::statics
