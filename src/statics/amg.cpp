// hypre BoomerAMG preconditioner of the tangent's symmetric part (amg.hpp).
#include "quasigran/statics/amg.hpp"

#include "quasigran/core/types.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <vector>

#ifdef QG_HAVE_HYPRE
#define OMPI_SKIP_MPICXX 1  // the C API only (hypre includes mpi.h)
#define MPICH_SKIP_MPICXX 1
#include <HYPRE.h>
#include <HYPRE_parcsr_ls.h>
#include <mpi.h>

#include <cstdlib>
#endif

namespace qg::statics {

#ifdef QG_HAVE_HYPRE

bool amg_available() { return true; }

namespace {

void finalize_mpi() {
  int done = 0;
  MPI_Finalized(&done);
  if (!done) {
    HYPRE_Finalize();
    MPI_Finalize();
  }
}

// MPI for hypre's MPI_COMM_SELF objects: initialised once per process unless the program did.
void ensure_mpi() {
  static const bool ready = [] {
    int started = 0;
    MPI_Initialized(&started);
    if (!started) {
      int provided = 0;
      MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
      std::atexit(finalize_mpi);
    }
    HYPRE_Init();
    return true;
  }();
  (void)ready;
}

}  // namespace

struct AmgPreconditioner::Impl {
  DofLayout dofs;
  AmgSettings settings;
  int block = 0, ng = 0, ns = 0;
  std::vector<int> perm;           // perm[original grain unknown] = index in the interleaved order
  std::vector<double> unit;        // original unknown = unit x interleaved unknown (1, or 1/a for rotations)
  std::vector<HYPRE_BigInt> index; // 0 .. ng-1
  std::vector<double> rb, xb;      // hypre-ordered work vectors
  Eigen::MatrixXd B, S, Z;         // grain-strain and strain-strain blocks of approx, K~^-1 B
  Eigen::PartialPivLU<Eigen::MatrixXd> schur;
  HYPRE_IJMatrix ij = nullptr;
  HYPRE_ParCSRMatrix par = nullptr;
  HYPRE_IJVector bv = nullptr, xv = nullptr;
  HYPRE_ParVector pb = nullptr, px = nullptr;
  HYPRE_Solver amg = nullptr;

  void release() {
    if (amg) HYPRE_BoomerAMGDestroy(amg);
    if (ij) HYPRE_IJMatrixDestroy(ij);
    amg = nullptr;
    ij = nullptr;
    par = nullptr;
  }
  ~Impl() {
    release();
    if (bv) HYPRE_IJVectorDestroy(bv);
    if (xv) HYPRE_IJVectorDestroy(xv);
  }
  void load_matrix(const SparseMatrix& approx);
  bool build_hierarchy();
  Eigen::VectorXd grain_apply(const Eigen::VectorXd& r);
};

AmgPreconditioner::AmgPreconditioner(const DofLayout& dofs, double a, AmgSettings settings)
    : impl_(std::make_unique<Impl>()) {
  ensure_mpi();
  Impl& m = *impl_;
  m.dofs = dofs;
  m.settings = settings;
  m.block = dofs.rotations ? 6 : 3;
  m.ng = dofs.grain_dofs();
  m.ns = dofs.strains;
  m.perm.resize(m.ng);
  m.unit.assign(m.ng, 1.0);
  for (int g = 0; g < dofs.active; ++g)
    for (int k = 0; k < 3; ++k) {
      m.perm[dofs.translation(g) + k] = m.block * g + k;
      if (dofs.rotations) {
        m.perm[dofs.rotation(g) + k] = m.block * g + 3 + k;
        m.unit[dofs.rotation(g) + k] = 1.0 / a;
      }
    }
  m.index.resize(m.ng);
  for (int i = 0; i < m.ng; ++i) m.index[i] = i;
  m.rb.resize(m.ng);
  m.xb.resize(m.ng);
  for (HYPRE_IJVector* v : {&m.bv, &m.xv}) {
    HYPRE_IJVectorCreate(MPI_COMM_SELF, 0, m.ng - 1, v);
    HYPRE_IJVectorSetObjectType(*v, HYPRE_PARCSR);
    HYPRE_IJVectorInitialize(*v);
    HYPRE_IJVectorAssemble(*v);
  }
  HYPRE_IJVectorGetObject(m.bv, reinterpret_cast<void**>(&m.pb));
  HYPRE_IJVectorGetObject(m.xv, reinterpret_cast<void**>(&m.px));
}

AmgPreconditioner::~AmgPreconditioner() = default;

// The grain block, interleaved and scaled (T K T with T = diag(unit)), into a hypre IJ matrix;
// the strain blocks into B and S.
void AmgPreconditioner::Impl::load_matrix(const SparseMatrix& approx) {
  release();
  std::vector<HYPRE_Int> counts(ng, 0);
  std::vector<HYPRE_BigInt> rows(ng), cols;
  std::vector<double> values;
  cols.reserve(approx.nonZeros());
  values.reserve(approx.nonZeros());
  B = Eigen::MatrixXd::Zero(ng, ns);
  S = Eigen::MatrixXd::Zero(ns, ns);
  // approx is symmetric: its column c is row c, given row by row to hypre.
  for (int c = 0; c < static_cast<int>(approx.outerSize()); ++c)
    for (SparseMatrix::InnerIterator it(approx, c); it; ++it) {
      const int r = static_cast<int>(it.row());
      if (c < ng && r < ng) {
        ++counts[c];
        cols.push_back(perm[r]);
        values.push_back(unit[r] * unit[c] * it.value());
      } else if (r < ng) {
        B(r, c - ng) = it.value();
      } else if (c >= ng) {
        S(r - ng, c - ng) = it.value();
      }
    }
  for (int c = 0; c < ng; ++c) rows[c] = perm[c];
  HYPRE_IJMatrixCreate(MPI_COMM_SELF, 0, ng - 1, 0, ng - 1, &ij);
  HYPRE_IJMatrixSetObjectType(ij, HYPRE_PARCSR);
  HYPRE_IJMatrixSetRowSizes(ij, counts.data());
  HYPRE_IJMatrixInitialize(ij);
  HYPRE_IJMatrixSetValues(ij, ng, counts.data(), rows.data(), cols.data(), values.data());
  HYPRE_IJMatrixAssemble(ij);
  HYPRE_IJMatrixGetObject(ij, reinterpret_cast<void**>(&par));
}

bool AmgPreconditioner::Impl::build_hierarchy() {
  HYPRE_BoomerAMGCreate(&amg);
  HYPRE_BoomerAMGSetPrintLevel(amg, 0);
  HYPRE_BoomerAMGSetMaxIter(amg, 1);  // one V-cycle per application, from a zero start
  HYPRE_BoomerAMGSetTol(amg, 0.0);
  HYPRE_BoomerAMGSetCoarsenType(amg, settings.coarsen_type);
  HYPRE_BoomerAMGSetInterpType(amg, settings.interp_type);
  HYPRE_BoomerAMGSetPMaxElmts(amg, settings.p_max);
  HYPRE_BoomerAMGSetStrongThreshold(amg, settings.strong_threshold);
  HYPRE_BoomerAMGSetAggNumLevels(amg, settings.aggressive_levels);
  HYPRE_BoomerAMGSetNumFunctions(amg, block);
  if (HYPRE_BoomerAMGSetup(amg, par, pb, px) != 0) {
    HYPRE_ClearAllErrors();
    return false;
  }
  Z.resize(ng, ns);
  for (int k = 0; k < ns; ++k) Z.col(k) = grain_apply(B.col(k));
  if (ns > 0) {
    schur = (S - B.transpose() * Z).partialPivLu();
    const Eigen::VectorXd check = schur.solve(Eigen::VectorXd::Ones(ns));
    if (!check.allFinite()) return false;
  }
  return Z.allFinite();
}

Eigen::VectorXd AmgPreconditioner::Impl::grain_apply(const Eigen::VectorXd& r) {
  for (int i = 0; i < ng; ++i) rb[perm[i]] = unit[i] * r[i];
  std::fill(xb.begin(), xb.end(), 0.0);
  HYPRE_IJVectorSetValues(bv, ng, index.data(), rb.data());
  HYPRE_IJVectorSetValues(xv, ng, index.data(), xb.data());
  HYPRE_BoomerAMGSolve(amg, par, pb, px);
  HYPRE_IJVectorGetValues(xv, ng, index.data(), xb.data());
  Eigen::VectorXd x(ng);
  for (int i = 0; i < ng; ++i) x[i] = unit[i] * xb[perm[i]];
  return x;
}

bool AmgPreconditioner::setup(const SparseMatrix& approx) {
  impl_->load_matrix(approx);
  return impl_->build_hierarchy();
}

Eigen::VectorXd AmgPreconditioner::apply(const Eigen::VectorXd& r) {
  Impl& m = *impl_;
  Eigen::VectorXd x(m.ng + m.ns);
  const Eigen::VectorXd y = m.grain_apply(r.head(m.ng));
  if (m.ns == 0) return y;
  const Eigen::VectorXd e = m.schur.solve(r.tail(m.ns) - m.B.transpose() * y);
  x.head(m.ng) = y - m.Z * e;
  x.tail(m.ns) = e;
  return x;
}

#else  // built without hypre

bool amg_available() { return false; }

struct AmgPreconditioner::Impl {};

AmgPreconditioner::AmgPreconditioner(const DofLayout&, double, AmgSettings) {
  throw Error("the AMG preconditioner needs hypre (libhypre-dev), absent at build time");
}
AmgPreconditioner::~AmgPreconditioner() = default;
bool AmgPreconditioner::setup(const SparseMatrix&) { return false; }
Eigen::VectorXd AmgPreconditioner::apply(const Eigen::VectorXd& r) { return r; }

#endif

}  // namespace qg::statics
