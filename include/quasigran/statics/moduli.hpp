#pragma once
// Elastic moduli of a state (SPEC §5 outputs): the macroscopic stiffness tensor of the periodic
// cell from K = G^T k G with every frictional contact sticking, the grains relaxed by static
// condensation (condensation.hpp), and the Voigt (affine) estimate beside it (grains not
// relaxed: C_voigt = K_ee / V).
//
// Units and signs: C in Pa, Voigt order (11, 22, 33, 23, 13, 12) with engineering shears,
// compression positive for both stress and strain: d sigma_k = sum_l C_kl d e_l.
// The geometric (prestress) term, O(1/kappa) relative, is left out (SPEC); its relative size is
// reported. So is the O(P/C) difference between d(V sigma)/V and d sigma.
//
// Engineering constants come from the 3x3 block of the normal strains (shear strains held at
// zero, as in the orthorhombic cell of the MD triaxial test): axial loading along axis a with the
// two lateral stresses fixed gives E_a = 1 / S_aa and nu_ab = -S_ba / S_aa, S = C3^-1. E_m and
// nu_m are those of axis 1 (the triaxial axis). Bulk modulus B = 1 / sum_ab S_ab (isotropic
// stress). Shear modulus G = mean(C44, C55, C66) with shear DOFs, (C_aa - C_ab)/2 averaged over
// the three pairs otherwise (G_normal, reported in both cases).
#include "quasigran/statics/condensation.hpp"
#include "quasigran/statics/network.hpp"

#include <nlohmann/json.hpp>
#include <string>

namespace qg::statics {

struct ModuliSettings {
  StrainDofs strains = StrainDofs::Full;
  CondensationSettings condensation;
  // A strain mode is a mechanism when its eigenvalue of C is below mechanism_tol * max |eig|.
  double mechanism_tol = 1e-8;
  // The condensation residual above which the result is refused (NumericalIssue).
  double residual_tol = 1e-6;
};

struct EngineeringModuli {
  double young[3] = {0, 0, 0};  // E_a, axial along a, lateral stresses fixed
  double poisson[3] = {0, 0, 0};  // mean of nu_ab, nu_ac for axial axis a
  double E_m = 0, nu_m = 0;     // axis 1
  double bulk = 0;
  double shear = 0;             // from the shear DOFs (or G_normal without them)
  double shear_normal = 0;      // (C_aa - C_ab)/2 averaged
  bool defined = false;         // false when the normal-strain block is singular
};

struct ModuliResult {
  Eigen::MatrixXd C, C_voigt;  // Pa, strains x strains
  EngineeringModuli exact, voigt;
  bool mechanism = false;      // C has a (near) zero eigenvalue
  std::string mechanism_detail;  // which strain mode, when mechanism
  Eigen::VectorXd mechanism_mode;
  double min_eigen_ratio = 0;  // min eig / max |eig| of C
  double residual = 0, shift = 0;
  double geometric_ratio = 0;  // |K_geo| / |G^T k G|
  int active_grains = 0, contacts = 0, two_contact_grains = 0;
  std::size_t rattlers = 0;
  double pressure = 0, volume = 0;
  double seconds_assembly = 0, seconds_factor = 0;
};

// Eigen-style solver: compute(), info(), result().
class ModuliSolver {
 public:
  explicit ModuliSolver(ModuliSettings settings = {}) : settings_(settings) {}
  // The state must carry the forces of an equilibrium (they give the network and the pressure).
  ModuliSolver& compute(const State& state);
  // Success (a macroscopic mechanism is a result: ModuliResult::mechanism), or NumericalIssue
  // (the condensation failed or its residual is above residual_tol), with the message saying
  // which; iterations: the condensation's CG refinements; seconds: assembly and condensation.
  const SolverInfo& info() const { return info_; }
  const ModuliResult& result() const { return result_; }

 private:
  ModuliSettings settings_;
  SolverInfo info_;
  ModuliResult result_;
};

EngineeringModuli engineering_moduli(const Eigen::MatrixXd& C);
nlohmann::json to_json(const ModuliResult& r);

}  // namespace qg::statics
