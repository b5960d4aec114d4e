// Algebraic multigrid against the CHOLMOD factor as the preconditioner of the static path's
// GMRES (issue 15), measured on linear systems dumped from real paths (one file per solve:
// the consistent tangent, its symmetric part, the symmetric part last factored, the right-hand
// side, the row scaling, the path's GMRES tolerance and iteration count). Each system is solved
// by the path's GMRES (tangent.hpp: gmres_solve, same scaling, restart and tolerance) with
//   fresh   CHOLMOD supernodal factor of this symmetric part (factor CPU reported apart),
//   stale   CHOLMOD factor of the symmetric part the path last factored (what the path used),
//   amg-old the same, set up on the symmetric part the path last factored (a hierarchy kept as
//           long as the factor is).
//   amg     qg::statics::AmgPreconditioner (amg.hpp: hypre BoomerAMG, one V-cycle per
//           application, the strain unknowns eliminated around it), set up on this symmetric part,
// Prints one line per system and variant: setup CPU s, iterations, apply CPU ms, total CPU s.
// The dumps come from a build with bench/amg_dump.patch applied (a debugging patch, not part of
// the library: it reads QG_DUMP_DIR and QG_DUMP_EVERY and writes every n-th solve's system):
//   git apply bench/amg_dump.patch && cmake --build build --target static_profile
//   QG_DUMP_DIR=dumps QG_DUMP_EVERY=3 build/bin/static_profile STATE 0.8 0.1; git apply -R bench/amg_dump.patch
// Usage: amg_probe [options] FILE... (OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1)
// Options (before the files): --variants fresh,stale,amg,amg-old; AmgSettings' --theta, --pmax,
// --agg, --coarsen, --interp.
#include "quasigran/statics/amg.hpp"
#include "quasigran/statics/tangent.hpp"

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
  qg::statics::AmgSettings s;
  std::string variants = "fresh,stale,amg,amg-old";
  int first = 1;
  for (; first < argc && std::string(argv[first]).rfind("--", 0) == 0; first += 2) {
    const std::string k = argv[first], v = first + 1 < argc ? argv[first + 1] : "";
    if (k == "--variants") variants = v;
    else if (k == "--theta") s.strong_threshold = std::atof(v.c_str());
    else if (k == "--pmax") s.p_max = std::atoi(v.c_str());
    else if (k == "--agg") s.aggressive_levels = std::atoi(v.c_str());
    else if (k == "--coarsen") s.coarsen_type = std::atoi(v.c_str());
    else if (k == "--interp") s.interp_type = std::atoi(v.c_str());
    else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 1;
    }
  }
  auto has = [&](const char* v) {
    return ("," + variants + ",").find(std::string(",") + v + ",") != std::string::npos;
  };
  try {
    // MPI's start (first AMG use), untimed.
    if (has("amg") || has("amg-old")) qg::statics::AmgPreconditioner start(qg::statics::DofLayout{1, true, 0}, 1.0);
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
        auto cholmod = [&](const Eigen::VectorXd& v) { return Eigen::VectorXd(llt.solve(v)); };
        if (has("fresh")) {
          const double t0 = cpu_now();
          llt.factorize(d.approx);
          const double setup = cpu_now() - t0;
          print(argv[f], "fresh", d, run_gmres(d, cholmod, setup));
        }
        if (has("stale")) {
          llt.factorize(d.factored);
          print(argv[f], "stale", d, run_gmres(d, cholmod, 0));
        }
      }
      qg::statics::DofLayout dofs;  // incremental.cpp's layout: 3 g translations, 3 g rotations, 3 strains
      dofs.active = grains;
      dofs.rotations = true;
      dofs.strains = static_cast<int>(n - 6 * grains);
      for (const char* v : {"amg", "amg-old"}) {
        if (!has(v)) continue;
        const double t0 = cpu_now();
        qg::statics::AmgPreconditioner amg(dofs, a, s);
        if (!amg.setup(std::string(v) == "amg-old" ? d.factored : d.approx))
          throw std::runtime_error("AMG setup failed");
        const double setup = cpu_now() - t0;
        print(argv[f], v, d, run_gmres(d, [&](const Eigen::VectorXd& r) { return amg.apply(r); }, setup));
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "amg_probe: %s\n", e.what());
    return 1;
  }
  return 0;
}
