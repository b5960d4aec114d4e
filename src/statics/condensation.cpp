// Static condensation of the grain DOFs (condensation.hpp): the Schur complement of K_gg and
// the norms used to judge it.
#include "quasigran/statics/condensation.hpp"

#include <chrono>
#include <cmath>

namespace qg::statics {

double frobenius(const Eigen::MatrixXd& m) {
  double s = 0;
  const double* p = m.data();
  for (Eigen::Index k = 0; k < m.size(); ++k) s += p[k] * p[k];
  return std::sqrt(s);
}

double max_abs(const Eigen::VectorXd& v) {
  double m = 0;
  for (Eigen::Index k = 0; k < v.size(); ++k) m = std::max(m, std::abs(v[k]));
  return m;
}

GrainCondensation::GrainCondensation(CondensationSettings settings) : settings_(settings) {}
GrainCondensation::~GrainCondensation() = default;
GrainCondensation::GrainCondensation(GrainCondensation&&) noexcept = default;
GrainCondensation& GrainCondensation::operator=(GrainCondensation&&) noexcept = default;

GrainCondensation& GrainCondensation::compute(const SparseMatrix& K, int grain_dofs) {
  const auto t0 = std::chrono::steady_clock::now();
  info_ = SolverInfo{};
  if (K.rows() != K.cols() || grain_dofs < 0 || grain_dofs > K.cols()) {
    info_ = {Status::InvalidInput,
             "condensation: a square K with 0 <= grain_dofs <= " + std::to_string(K.cols()) + " expected (K is " +
                 std::to_string(K.rows()) + " x " + std::to_string(K.cols()) + ", grain_dofs " +
                 std::to_string(grain_dofs) + ")"};
    return *this;
  }
  const int g = grain_dofs, ne = static_cast<int>(K.cols()) - g;
  const SparseMatrix Kgg = K.topLeftCorner(g, g);
  const Eigen::MatrixXd Kge = Eigen::MatrixXd(K.topRightCorner(g, ne));
  const Eigen::MatrixXd Kee = Eigen::MatrixXd(K.bottomRightCorner(ne, ne));
  double mean_diag = 0;
  for (int k = 0; k < g; ++k) mean_diag += Kgg.coeff(k, k);
  mean_diag /= std::max(1, g);
  shift_ = settings_.regularization * mean_diag;

  factor_ = std::make_unique<Factor>();
  factor_->cholmod().print = 0;  // the library prints nothing: a failure is reported in info()
  factor_->setShift(shift_);
  factor_->compute(Kgg);
  if (factor_->info() != Eigen::Success) {
    info_ = {Status::NumericalIssue, "condensation: CHOLMOD could not factor the shifted grain block K_gg + s I "
                                     "(not positive definite)"};
    info_.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return *this;
  }
  // Scale of K_ge: sqrt(tr K_gg tr K_ee) bounds it (Cauchy-Schwarz on the PSD K). Not |K_ge|
  // itself, which is round-off when the affine field is already in equilibrium (lattices).
  double tr_ee = 0;
  for (int k = 0; k < ne; ++k) tr_ee += Kee(k, k);
  const double ref = std::sqrt(mean_diag * g * tr_ee);
  // Unshifted K_gg X = -K_ge by conjugate gradients preconditioned with the shifted factor.
  // Preconditioned, a mode of stiffness lambda has eigenvalue lambda / (lambda + s): 1 for the
  // bulk, a few soft outliers that CG removes in a few iterations (plain iterative refinement
  // converges like (s / (lambda + s))^k, too slowly on soft modes), and 0 on exact null modes,
  // which the right-hand side does not excite.
  X_.resize(g, ne);
  refinements_ = 0;
  double worst = 0;
  for (int col = 0; col < ne; ++col) {
    const Eigen::VectorXd b = -Kge.col(col);
    Eigen::VectorXd x = factor_->solve(b);
    Eigen::VectorXd r = b - Kgg * x;
    Eigen::VectorXd z = factor_->solve(r), p = z;
    double rz = r.dot(z);
    int it = 0;
    for (; it < settings_.max_refinements && frobenius(r) > settings_.refine_tol * ref; ++it) {
      const Eigen::VectorXd Kp = Kgg * p;
      const double pKp = p.dot(Kp);
      if (!(pKp > 0)) break;  // p on a null mode: nothing left to gain
      const double alpha = rz / pKp;
      x += alpha * p;
      r -= alpha * Kp;
      z = factor_->solve(r);
      const double rz_new = r.dot(z);
      p = z + (rz_new / rz) * p;
      rz = rz_new;
    }
    refinements_ = std::max(refinements_, it);
    X_.col(col) = x;
    worst = std::max(worst, frobenius(Kgg * x - b));
  }
  residual_ = ref > 0 ? worst / ref : 0.0;
  S_ = Kee + Kge.transpose().lazyProduct(X_);  // lazy: ne x ne is tiny, and no gemm kernel
  info_ = {Status::Success, "condensed", refinements_,
           std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()};
  return *this;
}

Eigen::MatrixXd GrainCondensation::solve(const Eigen::MatrixXd& b) const { return factor_->solve(b); }

}  // namespace qg::statics
