// Restarted, right-preconditioned GMRES (Saad, Iterative Methods for Sparse Linear Systems,
// Alg. 9.5), modified Gram-Schmidt with one reorthogonalisation pass, Givens rotations.
// Included by tangent.hpp.
#pragma once
#include <Eigen/Dense>
#include <cmath>

namespace qg::statics {

template <class ApplyA, class ApplyM>
LinearSolveInfo gmres_solve(const ApplyA& apply_a, const ApplyM& apply_m, const Eigen::VectorXd& b,
                            Eigen::VectorXd& x, double tolerance, int restart, int max_iterations) {
  LinearSolveInfo info;
  const Eigen::Index n = b.size();
  x = Eigen::VectorXd::Zero(n);
  const double bnorm = b.norm();
  if (!(bnorm > 0)) {
    info.converged = true;
    return info;
  }
  const int m = std::max(1, restart);
  Eigen::MatrixXd V(n, m + 1);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(m + 1, m);
  Eigen::VectorXd cs(m), sn(m), g(m + 1);
  Eigen::VectorXd r = b, w(n), z(n);
  double rnorm = bnorm;
  while (info.iterations < max_iterations) {
    V.col(0) = r / rnorm;
    g.setZero();
    g[0] = rnorm;
    H.setZero();
    int k = 0;
    for (; k < m && info.iterations < max_iterations; ++k) {
      ++info.iterations;
      z = apply_m(V.col(k));
      w = apply_a(z);
      for (int pass = 0; pass < 2; ++pass)
        for (int i = 0; i <= k; ++i) {
          const double h = V.col(i).dot(w);
          H(i, k) += h;
          w -= h * V.col(i);
        }
      H(k + 1, k) = w.norm();
      if (H(k + 1, k) > 0) V.col(k + 1) = w / H(k + 1, k);
      for (int i = 0; i < k; ++i) {  // previous rotations
        const double t = cs[i] * H(i, k) + sn[i] * H(i + 1, k);
        H(i + 1, k) = -sn[i] * H(i, k) + cs[i] * H(i + 1, k);
        H(i, k) = t;
      }
      const double d = std::hypot(H(k, k), H(k + 1, k));
      cs[k] = d > 0 ? H(k, k) / d : 1.0;
      sn[k] = d > 0 ? H(k + 1, k) / d : 0.0;
      H(k, k) = d;
      H(k + 1, k) = 0;
      g[k + 1] = -sn[k] * g[k];
      g[k] = cs[k] * g[k];
      if (std::abs(g[k + 1]) <= tolerance * bnorm || !(H(k, k) > 0)) {
        ++k;
        break;
      }
    }
    // x += M^-1 V_k y, y = H_k^-1 g_k (upper triangular).
    Eigen::VectorXd y = H.topLeftCorner(k, k).triangularView<Eigen::Upper>().solve(g.head(k));
    x += apply_m(V.leftCols(k) * y);
    r = b - apply_a(x);  // the true residual (the recurrence's can drift)
    rnorm = r.norm();
    info.relative_residual = rnorm / bnorm;
    if (!std::isfinite(rnorm)) break;
    if (rnorm <= tolerance * bnorm) {
      info.converged = true;
      break;
    }
  }
  return info;
}

}  // namespace qg::statics
