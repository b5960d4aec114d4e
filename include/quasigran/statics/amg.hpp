#pragma once
// Algebraic multigrid (hypre BoomerAMG, one V-cycle per application) as the preconditioner of
// the static path's GMRES, in place of the CHOLMOD factor (TangentSolverSettings::preconditioner,
// tangent.hpp). It approximates the inverse of the tangent's symmetric part (`approx`):
//   - the grain block is reordered grain by grain (6 unknowns per grain: 3 translations, then the
//     3 rotations measured as a * theta, so that all entries have the units of a stiffness) and
//     handed to BoomerAMG as a system of 6 functions (unknown-based coarsening: HMIS, extended+i
//     interpolation, at most 4 entries per row of P, strong threshold 0.5, one level of
//     aggressive coarsening);
//   - the strain unknowns (whose rows couple to every grain) are kept out of the hierarchy and
//     eliminated exactly around it: Z = K~^-1 B (one V-cycle per strain), S~ = S - B^T Z, so that
//     one application costs one V-cycle.
// hypre is built with MPI: the first use initialises MPI (MPI_COMM_SELF only; OpenMPI's singleton
// start forks its `orted` helper once per process) unless the program already did, and
// finalises it at exit. Without hypre at build time, amg_available() is false and constructing
// an AmgPreconditioner throws qg::Error.
#include "quasigran/statics/preconditioner.hpp"
#include "quasigran/statics/rigidity.hpp"

#include <memory>

namespace qg::statics {

struct AmgSettings {
  double strong_threshold = 0.5;
  int coarsen_type = 10;     // HMIS
  int interp_type = 6;       // extended+i
  int p_max = 4;             // entries per row of the interpolation
  int aggressive_levels = 1;
};

class AmgPreconditioner {
 public:
  // dofs: the layout of the matrices (network.hpp); a: the length rotations are scaled by.
  AmgPreconditioner(const DofLayout& dofs, double a, AmgSettings settings = {});
  ~AmgPreconditioner();
  AmgPreconditioner(const AmgPreconditioner&) = delete;
  AmgPreconditioner& operator=(const AmgPreconditioner&) = delete;
  // Builds the hierarchy of approx (symmetric, the layout of dofs). False when hypre fails or the
  // strain Schur complement is singular.
  bool setup(const SparseMatrix& approx);
  // x ~ approx^-1 r (after a successful setup).
  Eigen::VectorXd apply(const Eigen::VectorXd& r);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace qg::statics
