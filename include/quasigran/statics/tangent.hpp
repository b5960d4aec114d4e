#pragma once
// The Newton matrices of the incremental problem (incremental.hpp), and the linear solver that
// uses them.
//
// TangentAssembler fixes one sparsity pattern for a whole path: every contact of the network
// (whatever its status: an open contact may close again, a sticking one slide), the grain-block
// diagonal and the strain block. Each assembly then only refills values, contact by contact, into
// two matrices of that pattern:
//   exact  -dR/dq, the consistent tangent: G^T k G with the sliding coupling, + K_geo, + the
//          derivative of V sigma_target on the strain rows (all 3x3 terms);
//   approx its symmetric positive definite part: no sliding coupling, no K_geo, the volume term
//          on the diagonal only, for CHOLMOD.
// Both carry the same shift on the grain block (floppy modes) and, on a strain-controlled axis, an
// identity row and column.
//
// TangentSolver solves exact * x = b by GMRES, right-preconditioned with a CHOLMOD supernodal
// factor of approx, or with an algebraic multigrid hierarchy of approx (amg.hpp;
// TangentSolverSettings::preconditioner). The symbolic analysis is done once per pattern; the
// numeric factor (or the hierarchy) is kept across Newton iterations and increments, and
// refreshed only when GMRES needs many iterations (the tangent has drifted from the factored
// one). Equations are scaled to the Newton residual's units (force / a^2 P, torque / a^3 P,
// stress / P) so that the GMRES norm is the one that matters.
#include "quasigran/statics/amg.hpp"
#include "quasigran/statics/preconditioner.hpp"
#include "quasigran/statics/rigidity.hpp"

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCore>
#include <memory>
#include <utility>
#include <vector>

namespace qg::statics {

class TangentAssembler {
 public:
  explicit TangentAssembler(const Network& net);
  // net: the network at the trial configuration (same contacts as at construction, any status);
  // sigma: the target stresses (their V sigma is the strain rows' load); shift: relative diagonal
  // shift of the grain block; fixed_strain: a strain DOF index (0..2) that is prescribed, or -1.
  // dft_dh: per contact, the derivative of its tangential force with respect to the deflection
  // over the increment (contact_main_blocks); empty for none.
  // damping: pseudo-transient term, damping x diag(approx) added to both matrices on every
  // unknown (0 for a Newton matrix; incremental.cpp's continuation).
  // exact_blocks: per contact, its block of exact over contact_columns in place of the closed form
  // (contact_main_blocks + geometric_block; the law in sub-steps); empty for none.
  // undamped_diagonals: where given, both matrices' diagonals before the damping (for redamp).
  void assemble(const Network& net, const std::vector<Vec3>& dft_dh, const Vec3& sigma, double shift,
                int fixed_strain, SparseMatrix& exact, SparseMatrix& approx, double damping = 0,
                const std::vector<Eigen::MatrixXd>& exact_blocks = {},
                std::pair<Eigen::VectorXd, Eigen::VectorXd>* undamped_diagonals = nullptr) const;
  // The same matrices with another damping: only the diagonals change (the continuation's
  // rejected step, same point). The result is bitwise assemble()'s with that damping.
  void redamp(const std::pair<Eigen::VectorXd, Eigen::VectorXd>& undamped_diagonals, double damping, int fixed_strain,
              SparseMatrix& exact, SparseMatrix& approx) const;
  const SparseMatrix& pattern() const { return pattern_; }

 private:
  SparseMatrix pattern_;               // the union pattern (values unused)
  std::vector<int> slot_offset_;       // contact k's slots: slots_[slot_offset_[k] ...], column-major block
  std::vector<int> slots_;             // positions into the value array
  std::vector<int> diagonal_slots_;    // position of (i, i)
  std::vector<int> strain_slots_;      // (strain k, strain l), row-major 3x3 (or strains^2)
  int first_strain_ = 0;               // the DOF index of strain 0
};

struct TangentSolverSettings {
  Preconditioner preconditioner = Preconditioner::Cholmod;
  // Preconditioner::Auto: AMG above this predicted nnz(L), about 700 grains: the shipped 500-grain
  // packings (at most 6.6e5) keep the factor, larger ones take AMG, which was faster on most
  // networks of 1000 grains and more (the pairs measured, and the one it loses:
  // docs/static-solver.md, "Which preconditioner").
  double amg_above_factor_nonzeros = 1e6;
  // Bytes a CHOLMOD factor may take (0: this machine's physical memory). A pattern whose
  // predicted factor is larger (or past 32-bit indices) is refused with Cholmod, goes to AMG with Auto.
  double factor_memory_limit = 0;
  double tolerance = 1e-4;       // GMRES: relative scaled residual of the linear system
  int restart = 100;
  int max_iterations = 400;
  // Refresh the factor when GMRES needed more than max(refactor_after, 2 x its count with the
  // factor fresh) iterations. A factorization costs as much as many preconditioned iterations
  // (docs/static-solver.md, "Why this is fast").
  int refactor_after = 30;
};

struct LinearSolveInfo {
  bool converged = false;
  int iterations = 0;            // GMRES iterations (one preconditioner solve each)
  bool refactored = false;       // a fresh factorization was made for this solve
  double relative_residual = 0;
};

class TangentSolver {
 public:
  // dofs: the layout of the pattern, needed by Preconditioner::Amg (which also takes the length
  // that rotations are measured with from row_scale: a = translation scale / rotation scale).
  TangentSolver(const SparseMatrix& pattern, Eigen::VectorXd row_scale, TangentSolverSettings settings = {},
                const DofLayout& dofs = {});
  // Factors approx (same pattern as at construction), or builds its AMG hierarchy. False when it
  // is not positive definite (CHOLMOD) or the hierarchy fails.
  bool factorize(const SparseMatrix& approx);
  bool has_factor() const { return factored_; }
  // Solves exact x = b; refactors from approx when the stale factor makes GMRES slow or fail.
  // tolerance: GMRES's relative tolerance for this solve (<= 0: the settings').
  LinearSolveInfo solve(const SparseMatrix& exact, const SparseMatrix& approx, const Eigen::VectorXd& b,
                        Eigen::VectorXd& x, double tolerance = 0);
  int factorizations() const { return factorizations_; }
  int gmres_iterations() const { return gmres_iterations_; }
  double factor_seconds() const { return factor_seconds_; }  // factorizations or AMG setups
  double gmres_seconds() const { return gmres_seconds_; }
  double precondition_seconds() const { return precondition_seconds_; }  // CHOLMOD solves / V-cycles in GMRES
  // CHOLMOD's symbolic analysis of the pattern, for diagnostics (zeros with Preconditioner::Amg;
  // with Auto the analysis that chose, whichever it chose).
  struct Analysis {
    long n = 0, nonzeros = 0;      // order and non-zeros of the pattern
    double factor_nonzeros = 0;    // nnz(L)
    double flops = 0;              // of one numeric factorization
    int ordering = 0;              // CHOLMOD's ordering method (CHOLMOD_AMD, CHOLMOD_METIS, ...)
  };
  const Analysis& analysis() const { return analysis_; }
  // The preconditioner in use: Cholmod or Amg (Auto resolved at construction).
  Preconditioner preconditioner() const { return amg_ ? Preconditioner::Amg : Preconditioner::Cholmod; }

 private:
  LinearSolveInfo gmres(const SparseMatrix& exact, const Eigen::VectorXd& b, Eigen::VectorXd& x, double tolerance);
  void make_amg(const DofLayout& dofs);

  std::unique_ptr<Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower>> llt_;  // Preconditioner::Cholmod
  std::unique_ptr<AmgPreconditioner> amg_;                                         // Preconditioner::Amg
  Eigen::VectorXd scale_;        // row scaling D
  TangentSolverSettings settings_;
  bool factored_ = false;
  int factorizations_ = 0, gmres_iterations_ = 0;
  double factor_seconds_ = 0, gmres_seconds_ = 0, precondition_seconds_ = 0;
  int fresh_iterations_ = 0;     // GMRES iterations of the first solve with the current factor
  Analysis analysis_;
};

// Restarted GMRES with right preconditioning: solves A x = b for x (starting from 0), where
// apply_a(v) = A v and apply_m(v) ~ A^-1 v. Stops when |b - A x| <= tolerance |b|.
template <class ApplyA, class ApplyM>
LinearSolveInfo gmres_solve(const ApplyA& apply_a, const ApplyM& apply_m, const Eigen::VectorXd& b,
                            Eigen::VectorXd& x, double tolerance, int restart, int max_iterations);

}  // namespace qg::statics

#include "quasigran/statics/gmres.ipp"
