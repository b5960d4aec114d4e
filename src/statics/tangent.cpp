// Newton matrices of the incremental problem on a fixed sparsity pattern, and their CHOLMOD
// factorization or AMG hierarchy (tangent.hpp).
#include "quasigran/statics/tangent.hpp"

#include "quasigran/core/types.hpp"
#include "quasigran/statics/stiffness.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <limits>
#include <string>

namespace qg::statics {

namespace {

// Position of (row, col) in a compressed column-major matrix (the entry must exist).
int slot_of(const SparseMatrix& m, int row, int col) {
  const int* begin = m.innerIndexPtr() + m.outerIndexPtr()[col];
  const int* end = m.innerIndexPtr() + m.outerIndexPtr()[col + 1];
  const int* it = std::lower_bound(begin, end, row);
  return static_cast<int>(it - m.innerIndexPtr());
}

}  // namespace

TangentAssembler::TangentAssembler(const Network& net) {
  const DofLayout& d = net.dofs;
  std::vector<Eigen::Triplet<double>> t;
  std::vector<std::vector<int>> cols(net.contacts.size());
  std::size_t total = 0;
  for (std::size_t k = 0; k < net.contacts.size(); ++k) {
    cols[k] = contact_columns(d, net.contacts[k]);
    total += cols[k].size() * cols[k].size();
  }
  t.reserve(total + d.size() + 9);
  for (const auto& c : cols)
    for (int a : c)
      for (int b : c) t.emplace_back(a, b, 1.0);
  for (int i = 0; i < d.size(); ++i) t.emplace_back(i, i, 1.0);
  for (int k = 0; k < d.strains; ++k)
    for (int l = 0; l < d.strains; ++l) t.emplace_back(d.strain(k), d.strain(l), 1.0);
  pattern_.resize(d.size(), d.size());
  pattern_.setFromTriplets(t.begin(), t.end());
  pattern_.makeCompressed();

  slot_offset_.resize(net.contacts.size() + 1, 0);
  slots_.reserve(total);
  for (std::size_t k = 0; k < cols.size(); ++k) {
    slot_offset_[k] = static_cast<int>(slots_.size());
    for (int b : cols[k])    // column-major over the block: (a, b) at b * ncol + a
      for (int a : cols[k]) slots_.push_back(slot_of(pattern_, a, b));
  }
  slot_offset_.back() = static_cast<int>(slots_.size());
  first_strain_ = d.grain_dofs();
  diagonal_slots_.resize(d.size());
  for (int i = 0; i < d.size(); ++i) diagonal_slots_[i] = slot_of(pattern_, i, i);
  for (int k = 0; k < d.strains; ++k)
    for (int l = 0; l < d.strains; ++l) strain_slots_.push_back(slot_of(pattern_, d.strain(k), d.strain(l)));
}

void TangentAssembler::assemble(const Network& net, const std::vector<Vec3>& dft_dh, const Vec3& sigma,
                                double shift, int fixed_strain, SparseMatrix& exact, SparseMatrix& approx,
                                double damping, const std::vector<Eigen::MatrixXd>& exact_blocks,
                                std::pair<Eigen::VectorXd, Eigen::VectorXd>* undamped_diagonals) const {
  const DofLayout& d = net.dofs;
  if (exact.nonZeros() != pattern_.nonZeros()) exact = pattern_;
  if (approx.nonZeros() != pattern_.nonZeros()) approx = pattern_;
  double* ve = exact.valuePtr();
  double* va = approx.valuePtr();
  std::fill(ve, ve + exact.nonZeros(), 0.0);
  std::fill(va, va + approx.nonZeros(), 0.0);
  for (std::size_t k = 0; k < net.contacts.size(); ++k) {
    const NetworkContact& c = net.contacts[k];
    if (c.status == ContactStatus::Open) continue;
    const int* slot = slots_.data() + slot_offset_[k];
    const Vec3 w = dft_dh.empty() ? Vec3::Zero() : dft_dh[k];
    ContactMainBlocks blocks = contact_main_blocks(net, c, w);
    if (exact_blocks.empty())
      blocks.exact += geometric_block(d, c);
    else
      blocks.exact = exact_blocks[k];
    const Eigen::MatrixXd& main_exact = blocks.exact;
    const Eigen::MatrixXd& main_sym = blocks.symmetric;
    const Eigen::Index nn = main_sym.size();
    for (Eigen::Index e = 0; e < nn; ++e) {  // both column-major, as the slots
      ve[slot[e]] += main_exact.data()[e];
      va[slot[e]] += main_sym.data()[e];
    }
  }
  // Floppy modes: a small shift of the grain block, relative to its mean diagonal.
  double mean = 0;
  for (int i = 0; i < d.grain_dofs(); ++i) mean += va[diagonal_slots_[i]];
  mean /= std::max(1, d.grain_dofs());
  for (int i = 0; i < d.grain_dofs(); ++i) {
    ve[diagonal_slots_[i]] += shift * mean;
    va[diagonal_slots_[i]] += shift * mean;
  }
  // -d(V sigma_k)/de_l = V sigma_k (V = V0 prod (1 - e_l)): all terms in exact, the diagonal in approx.
  for (int k = 0; k < std::min(3, d.strains); ++k)
    for (int l = 0; l < std::min(3, d.strains); ++l) {
      ve[strain_slots_[k * d.strains + l]] += net.volume * sigma[k];
      if (k == l) va[strain_slots_[k * d.strains + l]] += net.volume * sigma[k];
    }
  std::pair<Eigen::VectorXd, Eigen::VectorXd> local;
  std::pair<Eigen::VectorXd, Eigen::VectorXd>& undamped = undamped_diagonals ? *undamped_diagonals : local;
  undamped.first.resize(d.size());
  undamped.second.resize(d.size());
  for (int i = 0; i < d.size(); ++i) {
    undamped.first[i] = ve[diagonal_slots_[i]];
    undamped.second[i] = va[diagonal_slots_[i]];
  }
  redamp(undamped, damping, -1, exact, approx);
  if (fixed_strain >= 0) {  // prescribed strain: identity row and column
    const int e = d.strain(fixed_strain);
    for (SparseMatrix* m : {&exact, &approx})
      for (int col = 0; col < m->outerSize(); ++col)
        for (SparseMatrix::InnerIterator it(*m, col); it; ++it)
          if (it.row() == e || it.col() == e) it.valueRef() = (it.row() == it.col()) ? 1.0 : 0.0;
  }
}

void TangentAssembler::redamp(const std::pair<Eigen::VectorXd, Eigen::VectorXd>& undamped_diagonals, double damping,
                              int fixed_strain, SparseMatrix& exact, SparseMatrix& approx) const {
  double* ve = exact.valuePtr();
  double* va = approx.valuePtr();
  const Eigen::VectorXd& de = undamped_diagonals.first;
  const Eigen::VectorXd& da = undamped_diagonals.second;
  for (Eigen::Index i = 0; i < de.size(); ++i) {
    ve[diagonal_slots_[i]] = de[i];
    va[diagonal_slots_[i]] = da[i];
    if (damping > 0) {  // as assemble() adds it
      const double add = damping * da[i];
      ve[diagonal_slots_[i]] += add;
      va[diagonal_slots_[i]] += add;
    }
  }
  if (fixed_strain >= 0) {  // the identity row and column keep their 1 (assemble sets it last)
    const int e = diagonal_slots_[first_strain_ + fixed_strain];
    ve[e] = va[e] = 1.0;
  }
}

namespace {

// Why CHOLMOD's factor of an analysed pattern cannot be made here ("" where it can): the
// analysis failed (CHOLMOD_TOO_LARGE past 32-bit indices, out of memory), the factor has more
// entries than Eigen's int-indexed CHOLMOD interface holds, or more bytes than this machine.
// "n = ..., predicted nnz(L) ... (... GB)": the size both refusals name.
std::string factor_size(const TangentSolver::Analysis& a) {
  return "n = " + std::to_string(a.n) + ", predicted nnz(L) " + std::to_string(static_cast<long long>(a.factor_nonzeros)) +
         " (" + std::to_string(static_cast<long long>(a.factor_nonzeros * 8e-9 + 0.5)) + " GB)";
}

std::string factor_unfit(int status, const TangentSolver::Analysis& a, double memory) {
  const std::string size = factor_size(a);
  if (status != CHOLMOD_OK) return "its symbolic analysis failed (CHOLMOD status " + std::to_string(status) + "), " + size;
  if (a.factor_nonzeros > std::numeric_limits<int>::max()) return size + " past 32-bit indices";
  if (memory <= 0) memory = static_cast<double>(sysconf(_SC_PHYS_PAGES)) * static_cast<double>(sysconf(_SC_PAGE_SIZE));
  if (memory > 0 && 8.0 * a.factor_nonzeros > memory)
    return size + ", more than the " + std::to_string(memory * 1e-9).substr(0, 5) + " GB allowed (this machine's memory unless set)";
  return "";
}

}  // namespace

TangentSolver::TangentSolver(const SparseMatrix& pattern, Eigen::VectorXd row_scale, TangentSolverSettings settings,
                             const DofLayout& dofs)
    : scale_(std::move(row_scale)), settings_(settings) {
  analysis_.n = static_cast<long>(pattern.rows());
  analysis_.nonzeros = static_cast<long>(pattern.nonZeros());
  if (settings_.preconditioner == Preconditioner::Amg) {
    make_amg(dofs);
    return;
  }
  llt_ = std::make_unique<Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower>>();
  llt_->cholmod().print = 0;  // a failed LLT is handled by the caller: no stderr line
  llt_->analyzePattern(pattern);
  analysis_.factor_nonzeros = llt_->cholmod().lnz;
  analysis_.flops = llt_->cholmod().fl;
  analysis_.ordering = llt_->cholmod().method[llt_->cholmod().selected].ordering;
  const std::string unfit = factor_unfit(llt_->cholmod().status, analysis_, settings_.factor_memory_limit);
  if (settings_.preconditioner == Preconditioner::Auto && amg_available() &&
      (!unfit.empty() || analysis_.factor_nonzeros > settings_.amg_above_factor_nonzeros)) {
    llt_.reset();  // the symbolic factor of a large pattern holds memory AMG does not need
    make_amg(dofs);
    return;
  }
  // Eigen's factorize() would dereference the missing symbolic factor, or CHOLMOD would fail
  // (or the kernel kill the process) after minutes: refuse now, with the way out.
  if (!unfit.empty())
    throw Error("CHOLMOD cannot factor this tangent: " + unfit +
                (amg_available() ? "; use --preconditioner amg (or auto)"
                                 : "; this build has no hypre for --preconditioner amg (install libhypre-dev)"));
}

void TangentSolver::make_amg(const DofLayout& dofs) {
  if (dofs.size() != analysis_.n) throw Error("TangentSolver: the AMG preconditioner needs the DOF layout");
  const double a = dofs.rotations ? scale_[dofs.translation(0)] / scale_[dofs.rotation(0)] : 1.0;
  amg_ = std::make_unique<AmgPreconditioner>(dofs, a);
}

const char* to_string(Preconditioner p) {
  switch (p) {
    case Preconditioner::Cholmod: return "cholmod";
    case Preconditioner::Amg: return "amg";
    case Preconditioner::Auto: return "auto";
  }
  return "?";
}

namespace {
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

bool TangentSolver::factorize(const SparseMatrix& approx) {
  const auto t0 = std::chrono::steady_clock::now();
  if (amg_) {
    factored_ = amg_->setup(approx);
  } else {
    llt_->factorize(approx);
    factored_ = llt_->info() == Eigen::Success;
    // Not a property of the tangent (the caller would halve the increment and retry): the factor
    // does not fit. Say so, with its predicted size and the way out.
    if (!factored_ && llt_->cholmod().status == CHOLMOD_OUT_OF_MEMORY)
      throw Error("CHOLMOD ran out of memory factoring the tangent (" + factor_size(analysis_) +
                  "): use --preconditioner amg (or auto)");
  }
  factor_seconds_ += since(t0);
  if (factored_) ++factorizations_;
  return factored_;
}

LinearSolveInfo TangentSolver::gmres(const SparseMatrix& exact, const Eigen::VectorXd& b, Eigen::VectorXd& x,
                                     double tolerance) {
  const auto t0 = std::chrono::steady_clock::now();
  // Scaled system (D A M^-1 D^-1) y = D b, x = M^-1 D^-1 y: GMRES minimises the scaled residual.
  const Eigen::VectorXd inv = scale_.cwiseInverse();
  auto apply_a = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd { return scale_.cwiseProduct(exact * v); };
  auto apply_m = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
    const auto tp = std::chrono::steady_clock::now();
    Eigen::VectorXd z = amg_ ? amg_->apply(inv.cwiseProduct(v)) : Eigen::VectorXd(llt_->solve(inv.cwiseProduct(v)));
    precondition_seconds_ += since(tp);
    return z;
  };
  // apply_m maps scaled residuals to unknowns and apply_a unknowns to scaled residuals.
  LinearSolveInfo info = gmres_solve(apply_a, apply_m, scale_.cwiseProduct(b), x, tolerance,
                                     settings_.restart, settings_.max_iterations);
  gmres_iterations_ += info.iterations;
  gmres_seconds_ += since(t0);
  return info;
}

LinearSolveInfo TangentSolver::solve(const SparseMatrix& exact, const SparseMatrix& approx,
                                     const Eigen::VectorXd& b, Eigen::VectorXd& x, double tolerance) {
  const double tol = tolerance > 0 ? tolerance : settings_.tolerance;
  bool refactored = false;
  if (!factored_) {
    if (!factorize(approx)) return {};
    refactored = true;
  }
  LinearSolveInfo info = gmres(exact, b, x, tol);
  // Stale when GMRES needs many more iterations than it did with this factor fresh. A fresh
  // factor is not always fast (the sliding coupling is not in it): that count is the baseline, so
  // that a refactorization that cannot help is not repeated at every solve.
  const int slow = std::max(settings_.refactor_after, 2 * fresh_iterations_);
  if (!refactored && (!info.converged || info.iterations > slow)) {
    if (!factorize(approx)) return {};
    const int before = info.iterations;
    info = gmres(exact, b, x, tol);
    info.iterations += before;
    refactored = true;
    fresh_iterations_ = info.iterations - before;
  } else if (refactored) {
    fresh_iterations_ = info.iterations;
  }
  info.refactored = refactored;
  return info;
}

}  // namespace qg::statics
