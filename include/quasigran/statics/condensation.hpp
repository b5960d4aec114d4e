#pragma once
// Static condensation of the grain DOFs of a stiffness matrix: the macroscopic (strain) response
// with every grain at equilibrium. Written like an Eigen solver: compute(), then info(), then
// solve() / the condensed matrix.
//
// K = [K_gg K_ge; K_eg K_ee] (grain DOFs first, DofLayout). With the grains relaxed,
//   K_gg X = -K_ge  (X: grain displacements per unit strain),   S = K_ee + K_eg X,
// S the condensed stiffness (d(V sigma:B_k)/d e_l).
//
// Floppy modes. K_gg is singular by construction: the 3 global translations, grains that spin
// freely (2 contacts: rotation about the line through both contact points; any rotation about
// n at a contact costs nothing since there is no twisting resistance), and any other mechanism of
// the network. CHOLMOD's LLT fails on a singular matrix, so K_gg is factored with a diagonal shift
//   K_gg + s I,  s = regularization * mean(diag K_gg).
// Why that is harmless for the moduli: for the PSD main term K = G^T k G, a null vector z of
// K_gg satisfies K_eg z = 0 (z^T K z = 0 and K PSD imply K [z; 0] = 0), so the right-hand side
// has no component on the floppy modes and X converges to the minimum-norm solution as s -> 0;
// what the shift does to soft (non-null) modes, of stiffness lambda, is a relative bias s/lambda,
// removed by conjugate gradients on the unshifted K_gg preconditioned by the shifted factor (a
// few extra solves; tested: changing s by 100x changes S by < 1e-6 relative on a C packing). The independent check is the unshifted
// residual |K_gg X + K_ge| (residual()).
// A macroscopic mechanism (a strain mode the network does not resist) shows up as a zero
// eigenvalue of S, not as a failed factorization.
#include "quasigran/core/solver_info.hpp"
#include "quasigran/statics/rigidity.hpp"

#include <Eigen/CholmodSupport>
#include <Eigen/Core>
#include <memory>

namespace qg::statics {

struct CondensationSettings {
  double regularization = 1e-10;  // s / mean(diag K_gg)
  // Preconditioned CG on the unshifted K_gg X = -K_ge until the residual is below refine_tol
  // (relative to sqrt(tr K_gg tr K_ee)), at most max_refinements iterations per column.
  double refine_tol = 1e-13;
  int max_refinements = 100;
};

class GrainCondensation {
 public:
  explicit GrainCondensation(CondensationSettings settings = {});
  ~GrainCondensation();
  GrainCondensation(GrainCondensation&&) noexcept;
  GrainCondensation& operator=(GrainCondensation&&) noexcept;

  // Factors K_gg (the leading grain_dofs x grain_dofs block, symmetric: its lower triangle is
  // read) and condenses the trailing block. K must be symmetric (the main term G^T k G).
  GrainCondensation& compute(const SparseMatrix& K, int grain_dofs);
  // Success; NumericalIssue when CHOLMOD cannot factor the shifted K_gg (not positive
  // definite); InvalidInput for a K that is not square or grain_dofs outside [0, K.cols()].
  // iterations: the most CG refinements a column needed.
  const SolverInfo& info() const { return info_; }

  // x solving (K_gg + s I) x = b on the grain DOFs.
  Eigen::MatrixXd solve(const Eigen::MatrixXd& b) const;
  const Eigen::MatrixXd& condensed() const { return S_; }     // S
  const Eigen::MatrixXd& grain_response() const { return X_; }  // X
  // |K_gg X + K_ge|_F / sqrt(tr K_gg tr K_ee), unshifted (the denominator bounds |K_ge|_F).
  double residual() const { return residual_; }
  double shift() const { return shift_; }
  int refinements() const { return refinements_; }

 private:
  using Factor = Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower>;
  CondensationSettings settings_;
  std::unique_ptr<Factor> factor_;
  SolverInfo info_;
  Eigen::MatrixXd S_, X_;
  double residual_ = 0, shift_ = 0;
  int refinements_ = 0;
};

// Small helpers that avoid Eigen's vectorised reductions on dynamic vectors (GCC 12 with
// -march=native warns falsely inside its AVX-512 headers there).
double frobenius(const Eigen::MatrixXd& m);
double max_abs(const Eigen::VectorXd& v);

}  // namespace qg::statics
