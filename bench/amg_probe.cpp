// Algebraic multigrid against the CHOLMOD factor as the preconditioner of the static path's
// GMRES (issue 15), measured on linear systems dumped from real paths (one file per solve:
// the consistent tangent, its symmetric part, the symmetric part last factored, the right-hand
// side, the row scaling, the path's GMRES tolerance and iteration count). Each system is solved
// by the path's GMRES (tangent.hpp: gmres_solve, same scaling, restart and tolerance) with
//   fresh   CHOLMOD supernodal factor of this symmetric part (factor CPU reported apart),
//   stale   CHOLMOD factor of the symmetric part the path last factored (what the path used),
//   amg-old the same, set up on the symmetric part the path last factored (a hierarchy kept as
//           long as the factor is),
//   amg...  hypre BoomerAMG, one V-cycle per application, set up on this symmetric part; the
//           three strain unknowns are eliminated exactly around it (bordering: Schur complement
//           of the AMG-preconditioned grain block, three AMG applications per setup).
// Prints one line per system and variant: setup CPU s, iterations, apply CPU ms, total CPU s.
// Usage: amg_probe FILE... (OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1)
// Options (before the files): --variants fresh,stale,amg-u,amg-n  --scaling a|diag  --theta 0.5
#include "quasigran/statics/tangent.hpp"

#define OMPI_SKIP_MPICXX 1  // MPI's C API only
#define MPICH_SKIP_MPICXX 1
#include <HYPRE.h>
#include <HYPRE_parcsr_ls.h>
#include <mpi.h>

#include <Eigen/Dense>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <stdexcept>
#include <string>
#include <vector>

using qg::statics::LinearSolveInfo;
using SpMat = Eigen::SparseMatrix<double>;

namespace {

double cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Dump {
  SpMat exact, approx, factored;
  Eigen::VectorXd b, scale;
  double tol = 0;
  int path_iterations = 0, path_refactored = 0, path_converged = 0;
};

template <class T>
void read(FILE* f, T* p, std::size_t n) {
  if (std::fread(p, sizeof(T), n, f) != n) throw std::runtime_error("short dump file");
}

Dump load(const char* path) {
  FILE* f = std::fopen(path, "rb");
  if (!f) throw std::runtime_error(std::string("cannot open ") + path);
  long n = 0, nnz = 0;
  read(f, &n, 1);
  read(f, &nnz, 1);
  std::vector<int> outer(n + 1), inner(nnz);
  read(f, outer.data(), outer.size());
  read(f, inner.data(), inner.size());
  std::vector<double> ve(nnz), va(nnz), vf(nnz);
  read(f, ve.data(), ve.size());
  read(f, va.data(), va.size());
  read(f, vf.data(), vf.size());
  Dump d;
  d.b.resize(n);
  d.scale.resize(n);
  read(f, d.b.data(), n);
  read(f, d.scale.data(), n);
  read(f, &d.tol, 1);
  int meta[3];
  read(f, meta, 3);
  std::fclose(f);
  d.path_iterations = meta[0];
  d.path_refactored = meta[1];
  d.path_converged = meta[2];
  auto make = [&](const std::vector<double>& v) {
    Eigen::Map<const SpMat> m(n, n, nnz, outer.data(), inner.data(), v.data());
    return SpMat(m);
  };
  d.exact = make(ve);
  d.approx = make(va);
  d.factored = make(vf);
  return d;
}

struct Settings {
  std::string scaling = "a";   // rotations as a*theta ("a") or symmetric diagonal scaling ("diag")
  double theta = 0.5;          // strong threshold
  int pmax = 4, agg_levels = 1, coarsen = 10, interp = 6, relax = -1;
};

// BoomerAMG on the grain block of a symmetric part (grains interleaved: 6 unknowns per grain),
// with the strain unknowns eliminated around it.
class AmgPreconditioner {
 public:
  AmgPreconditioner(const SpMat& approx, int grains, double a, bool nodal, const Settings& s) : g_(grains) {
    const int ng = 6 * g_;
    n_ = static_cast<int>(approx.rows());
    ns_ = n_ - ng;
    perm_.resize(ng);  // perm_[old] = new
    for (int gi = 0; gi < g_; ++gi)
      for (int k = 0; k < 3; ++k) {
        perm_[3 * gi + k] = 6 * gi + k;
        perm_[3 * g_ + 3 * gi + k] = 6 * gi + 3 + k;
      }
    t_.resize(ng);
    for (int i = 0; i < ng; ++i) {
      if (s.scaling == "diag") t_[i] = 1.0 / std::sqrt(approx.coeff(i, i));
      else t_[i] = i < 3 * g_ ? 1.0 : 1.0 / a;
    }
    // The permuted, scaled grain block as CSR rows (approx is symmetric: its columns are rows).
    std::vector<std::vector<std::pair<int, double>>> rows(ng);
    B_ = Eigen::MatrixXd::Zero(ng, ns_);
    S_ = Eigen::MatrixXd::Zero(ns_, ns_);
    for (int col = 0; col < n_; ++col)
      for (SpMat::InnerIterator it(approx, col); it; ++it) {
        const int r = static_cast<int>(it.row());
        if (r < ng && col < ng) rows[perm_[r]].emplace_back(perm_[col], t_[r] * t_[col] * it.value());
        else if (r < ng) B_(r, col - ng) = it.value();
        else if (col >= ng) S_(r - ng, col - ng) = it.value();
      }
    HYPRE_IJMatrixCreate(MPI_COMM_SELF, 0, ng - 1, 0, ng - 1, &ij_);
    HYPRE_IJMatrixSetObjectType(ij_, HYPRE_PARCSR);
    std::vector<HYPRE_Int> sizes(ng);
    for (int i = 0; i < ng; ++i) sizes[i] = static_cast<HYPRE_Int>(rows[i].size());
    HYPRE_IJMatrixSetRowSizes(ij_, sizes.data());
    HYPRE_IJMatrixInitialize(ij_);
    for (int i = 0; i < ng; ++i) {
      std::vector<HYPRE_BigInt> cols;
      std::vector<double> vals;
      for (auto& [c, v] : rows[i]) {
        cols.push_back(c);
        vals.push_back(v);
      }
      HYPRE_Int nc = static_cast<HYPRE_Int>(cols.size());
      HYPRE_BigInt row = i;
      HYPRE_IJMatrixSetValues(ij_, 1, &nc, &row, cols.data(), vals.data());
    }
    HYPRE_IJMatrixAssemble(ij_);
    HYPRE_IJMatrixGetObject(ij_, reinterpret_cast<void**>(&par_));
    for (HYPRE_IJVector* v : {&bv_, &xv_}) {
      HYPRE_IJVectorCreate(MPI_COMM_SELF, 0, ng - 1, v);
      HYPRE_IJVectorSetObjectType(*v, HYPRE_PARCSR);
      HYPRE_IJVectorInitialize(*v);
      HYPRE_IJVectorAssemble(*v);
    }
    HYPRE_IJVectorGetObject(bv_, reinterpret_cast<void**>(&pb_));
    HYPRE_IJVectorGetObject(xv_, reinterpret_cast<void**>(&px_));
    idx_.resize(ng);
    for (int i = 0; i < ng; ++i) idx_[i] = i;
    HYPRE_BoomerAMGCreate(&amg_);
    HYPRE_BoomerAMGSetPrintLevel(amg_, 0);
    HYPRE_BoomerAMGSetMaxIter(amg_, 1);
    HYPRE_BoomerAMGSetTol(amg_, 0.0);
    HYPRE_BoomerAMGSetCoarsenType(amg_, s.coarsen);
    HYPRE_BoomerAMGSetInterpType(amg_, s.interp);
    HYPRE_BoomerAMGSetPMaxElmts(amg_, s.pmax);
    HYPRE_BoomerAMGSetStrongThreshold(amg_, s.theta);
    HYPRE_BoomerAMGSetAggNumLevels(amg_, s.agg_levels);
    if (s.relax >= 0) HYPRE_BoomerAMGSetRelaxType(amg_, s.relax);
    HYPRE_BoomerAMGSetNumFunctions(amg_, 6);
    if (nodal) HYPRE_BoomerAMGSetNodal(amg_, 4);
    HYPRE_BoomerAMGSetup(amg_, par_, pb_, px_);
    // Bordering: Z = K^-1 B, Schur S - B^T Z.
    Z_.resize(ng, ns_);
    for (int k = 0; k < ns_; ++k) Z_.col(k) = grain_apply(B_.col(k));
    schur_ = (S_ - B_.transpose() * Z_).partialPivLu();
  }
  ~AmgPreconditioner() {
    HYPRE_BoomerAMGDestroy(amg_);
    HYPRE_IJMatrixDestroy(ij_);
    HYPRE_IJVectorDestroy(bv_);
    HYPRE_IJVectorDestroy(xv_);
  }
  AmgPreconditioner(const AmgPreconditioner&) = delete;
  AmgPreconditioner& operator=(const AmgPreconditioner&) = delete;

  // ~ K^-1 r for the grain block (original ordering and units).
  Eigen::VectorXd grain_apply(const Eigen::VectorXd& r) {
    const int ng = 6 * g_;
    std::vector<double> rb(ng), xb(ng, 0.0);
    for (int i = 0; i < ng; ++i) rb[perm_[i]] = t_[i] * r[i];
    HYPRE_IJVectorSetValues(bv_, ng, idx_.data(), rb.data());
    HYPRE_IJVectorSetValues(xv_, ng, idx_.data(), xb.data());
    HYPRE_BoomerAMGSolve(amg_, par_, pb_, px_);
    HYPRE_IJVectorGetValues(xv_, ng, idx_.data(), xb.data());
    Eigen::VectorXd x(ng);
    for (int i = 0; i < ng; ++i) x[i] = t_[i] * xb[perm_[i]];
    return x;
  }
  Eigen::VectorXd apply(const Eigen::VectorXd& r) {
    const int ng = 6 * g_;
    Eigen::VectorXd x(n_);
    const Eigen::VectorXd y1 = grain_apply(r.head(ng));
    const Eigen::VectorXd y2 = schur_.solve(r.tail(ns_) - B_.transpose() * y1);
    x.head(ng) = y1 - Z_ * y2;
    x.tail(ns_) = y2;
    return x;
  }

 private:
  int g_, n_ = 0, ns_ = 0;
  std::vector<int> perm_;
  std::vector<double> t_;
  std::vector<HYPRE_BigInt> idx_;
  Eigen::MatrixXd B_, S_, Z_;
  Eigen::PartialPivLU<Eigen::MatrixXd> schur_;
  HYPRE_IJMatrix ij_{};
  HYPRE_ParCSRMatrix par_{};
  HYPRE_IJVector bv_{}, xv_{};
  HYPRE_ParVector pb_{}, px_{};
  HYPRE_Solver amg_{};
};

struct Outcome {
  double setup = 0, solve = 0;
  int iterations = 0;
  bool converged = false;
  double true_residual = 0;
};

template <class Apply>
Outcome run_gmres(const Dump& d, Apply&& m, double setup) {
  Outcome o;
  o.setup = setup;
  const Eigen::VectorXd inv = d.scale.cwiseInverse();
  auto apply_a = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd { return d.scale.cwiseProduct(d.exact * v); };
  auto apply_m = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd { return m(Eigen::VectorXd(inv.cwiseProduct(v))); };
  Eigen::VectorXd x;
  const double t0 = cpu_now();
  const Eigen::VectorXd sb = d.scale.cwiseProduct(d.b);
  LinearSolveInfo li = qg::statics::gmres_solve(apply_a, apply_m, sb, x, d.tol, 100, 400);
  o.solve = cpu_now() - t0;
  o.iterations = li.iterations;
  o.converged = li.converged;
  o.true_residual = (d.scale.cwiseProduct(d.exact * x - d.b)).norm() / sb.norm();
  return o;
}

void print(const char* file, const char* name, const Dump& d, const Outcome& o) {
  std::printf("%s %-8s n %ld tol %.0e path_it %d path_refact %d | setup %.3f s it %d apply %.2f ms total %.3f s "
              "conv %d res %.1e\n",
              file, name, static_cast<long>(d.b.size()), d.tol, d.path_iterations, d.path_refactored, o.setup,
              o.iterations, o.iterations ? 1e3 * o.solve / o.iterations : 0.0, o.setup + o.solve, o.converged ? 1 : 0,
              o.true_residual);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  HYPRE_Init();
  Settings s;
  std::string variants = "fresh,stale,amg-u,amg-n";
  int first = 1;
  for (; first < argc && std::string(argv[first]).rfind("--", 0) == 0; first += 2) {
    const std::string k = argv[first], v = first + 1 < argc ? argv[first + 1] : "";
    if (k == "--variants") variants = v;
    else if (k == "--scaling") s.scaling = v;
    else if (k == "--theta") s.theta = std::atof(v.c_str());
    else if (k == "--pmax") s.pmax = std::atoi(v.c_str());
    else if (k == "--agg") s.agg_levels = std::atoi(v.c_str());
    else if (k == "--coarsen") s.coarsen = std::atoi(v.c_str());
    else if (k == "--interp") s.interp = std::atoi(v.c_str());
    else if (k == "--relax") s.relax = std::atoi(v.c_str());
    else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 1;
    }
  }
  auto has = [&](const char* v) { return ("," + variants + ",").find(std::string(",") + v + ",") != std::string::npos; };
  for (int f = first; f < argc; ++f) {
    const Dump d = load(argv[f]);
    const long n = d.b.size();
    // DOF layout (incremental.cpp): 3 g translations, 3 g rotations, then the strains (3).
    const int grains = static_cast<int>((n - 3) / 6);
    const double a = d.scale[0] / d.scale[3 * grains];  // (1/a^2 P) / (1/a^3 P)
    using LLT = Eigen::CholmodSupernodalLLT<SpMat, Eigen::Lower>;
    if (has("fresh") || has("stale")) {
      LLT llt;
      llt.cholmod().print = 0;
      llt.analyzePattern(d.approx);
      if (has("fresh")) {
        const double t0 = cpu_now();
        llt.factorize(d.approx);
        const double setup = cpu_now() - t0;
        print(argv[f], "fresh", d, run_gmres(d, [&](const Eigen::VectorXd& v) { return Eigen::VectorXd(llt.solve(v)); }, setup));
      }
      if (has("stale")) {
        llt.factorize(d.factored);
        print(argv[f], "stale", d, run_gmres(d, [&](const Eigen::VectorXd& v) { return Eigen::VectorXd(llt.solve(v)); }, 0));
      }
    }
    for (const char* v : {"amg-u", "amg-n", "amg-old"}) {
      if (!has(v)) continue;
      const double t0 = cpu_now();
      // amg-old: the hierarchy of the symmetric part the path last factored (reused as the factor is).
      AmgPreconditioner amg(std::string(v) == "amg-old" ? d.factored : d.approx, grains, a, std::string(v) == "amg-n", s);
      const double setup = cpu_now() - t0;
      print(argv[f], v, d, run_gmres(d, [&](const Eigen::VectorXd& r) { return amg.apply(r); }, setup));
    }
  }
  HYPRE_Finalize();
  MPI_Finalize();
  return 0;
}
