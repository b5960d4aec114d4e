#pragma once
// The fixed contact network of an equilibrium state (SPEC §5): the grains that carry force, the
// contacts between them with their frames and stiffnesses, and the layout of the degrees of
// freedom (DOFs) the static solver works with. Everything else in qg::statics (rigidity matrix,
// stiffness, moduli, incremental equilibrium, force indeterminacy) is built on this.
//
// Conventions (the same as the MD engine and analysis/packing.hpp):
// - a contact c joins grains i < j; n is the unit normal from i to j (shortest periodic image),
//   r = x_j - x_i its branch vector; the contact force f = fn n + ft is the force i exerts on j;
// - strains are compressive positive: the cell maps x -> (I - E) x, E = sum_k e_k B_k
//   (strain_basis), so a positive e_0 shrinks axis 1;
// - the macroscopic strain DOFs are Voigt components with engineering shears
//   (e_0..e_2 = E_11, E_22, E_33; e_3..e_5 = 2E_23, 2E_13, 2E_12), so that the work conjugate of
//   e_k is V sigma:B_k = V sigma_aa (k < 3) or V sigma_ab (k >= 3).
#include "quasigran/core/contact_law.hpp"
#include "quasigran/core/state.hpp"

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace qg::statics {

// What a contact does in the current increment.
//   Sticking:     elastic in all three directions (KN, KT, KT).
//   Sliding:      |ft| = mu fn, tangential force along the slip; only its normal part is elastic.
//   Frictionless: mu = 0, normal direction only (one row of G).
//   Open:         fn = 0: carries nothing, contributes no row (the network never creates contacts).
enum class ContactStatus : std::uint8_t { Sticking, Sliding, Frictionless, Open };
const char* to_string(ContactStatus s);

struct NetworkContact {
  int state_index = -1;  // index into State::contacts
  int i = -1, j = -1;    // grain indices in the State
  int ai = -1, aj = -1;  // active-grain indices (DofLayout)
  Vec3 n, t1, t2;        // orthonormal contact frame, n from i to j, t2 = n x t1
  Vec3 r;                // branch vector x_j - x_i (shortest image)
  double dist = 0;       // |r|
  double h = 0;          // deflection Ri + Rj - |r| (from the positions, as the MD engine does)
  double r_eff = 0;      // Ri Rj / (Ri + Rj)
  double lever_i = 0, lever_j = 0;  // centre to contact point, R - h/2
  double kn = 0, kt = 0; // HertzNormal::stiffness(h), MindlinTangential::stiffness(kn)
  double fn = 0;         // stored elastic normal force
  Vec3 ft = Vec3::Zero();// stored tangential force (on j)
  ContactStatus status = ContactStatus::Sticking;
  int row = -1;          // first row of this contact in G (rows() rows), -1 when Open
  int rows() const {
    return status == ContactStatus::Open ? 0 : (status == ContactStatus::Frictionless ? 1 : 3);
  }
  Vec3 force() const { return fn * n + ft; }
};

// Which macroscopic strains are unknowns.
enum class StrainDofs : std::uint8_t { None = 0, Diagonal = 3, Full = 6 };

// Layout of the DOF vector q: [translations of active grains (3 each) | rotations (3 each, only
// when friction is on) | strains (0, 3 or 6)].
struct DofLayout {
  int active = 0;          // number of active (non-rattler) grains
  bool rotations = false;  // rotation DOFs present (mu > 0)
  int strains = 0;         // number of strain DOFs

  int translation(int a) const { return 3 * a; }
  int rotation(int a) const { return 3 * active + 3 * a; }  // only when rotations
  int strain(int k) const { return grain_dofs() + k; }
  int grain_dofs() const { return 3 * active * (rotations ? 2 : 1); }
  int size() const { return grain_dofs() + strains; }
};

struct NetworkSettings {
  StrainDofs strains = StrainDofs::Diagonal;
  // true: every frictional contact is Sticking (moduli, SPEC: "all contacts sticking");
  // false: a contact flagged sliding in the state, or with |ft| >= (1 - 1e-9) mu fn, is Sliding.
  bool all_sticking = true;
  // A contact is part of the network when both grains are non-rattlers and it carries force in
  // the sense of qg::coordination (fn > 1e-9 <fn>). Contacts between active grains below that
  // are kept, Open. Rattlers and their contacts are dropped.
};

struct Network {
  Cell cell;
  double volume = 0;
  Material material;
  HertzMindlin law;
  bool frictional = false;                // material.mu > 0
  std::vector<int> active_of_grain;       // -1 for rattlers
  std::vector<int> grain_of_active;
  std::vector<NetworkContact> contacts;   // state order, rattler contacts removed
  DofLayout dofs;
  int rows = 0;                           // rows of G
  double mean_diameter = 0;
  std::size_t rattlers = 0;

  // Sets each contact's row from its status; call after changing statuses.
  void assign_rows();
  std::size_t count(ContactStatus s) const;
};

// Extracts the network. Throws qg::Error when nothing is left (every grain a rattler).
Network extract_network(const State& s, const NetworkSettings& settings = {});

// The tangent basis extract_network gives a contact of normal n (depends on n only).
void contact_frame(const Vec3& n, Vec3& t1, Vec3& t2);

// B_k of the strain DOF k (Voigt, engineering shear: B_3 = (e2 e3^T + e3 e2^T) / 2, ...).
Mat3 strain_basis(int k);
// E = sum_k q_strain_k B_k (zero without strain DOFs).
Mat3 strain_tensor(const Network& net, const Eigen::VectorXd& q);
// Voigt vector of the work conjugates of the strains: V sigma:B_k (length net.dofs.strains).
Eigen::VectorXd stress_to_dofs(const Network& net, const Mat3& sigma);

// A DOF vector mapped back to the grains of the State (rattlers: zero).
struct GrainDisplacements {
  std::vector<Vec3> u;      // translation (fluctuation about the affine field -E x)
  std::vector<Vec3> theta;  // rotation (zero without rotation DOFs)
  Mat3 strain = Mat3::Zero();
};
GrainDisplacements to_grains(const Network& net, const Eigen::VectorXd& q);

}  // namespace qg::statics

namespace qg::statics {
// Refuses (qg::Error naming the residual) a state that is not in equilibrium by the SPEC §3
// criteria on the stored forces: max net force < tol a^2 P and net torque < tol a^3 P,
// P the mean contact pressure (which must be > 0). Returns P.
double require_equilibrium(const State& s, double tol = 1e-4);
}  // namespace qg::statics
