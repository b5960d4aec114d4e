#pragma once
// The rigidity (compatibility) matrix G of a network (SPEC §5) and the contact-force vector it
// acts on.
//
// Rows: each contact c contributes net.contacts[c].rows() rows starting at row c.row, the
// components of its relative displacement in its own frame: (delta.n, delta.t1, delta.t2), or
// delta.n alone for a frictionless contact. For a DOF vector q,
//   delta_c = u_j - u_i - E r_c - (lever_i theta_i + lever_j theta_j) x n,
// the displacement of j's contact point relative to i's. It is the velocity the MD contact law
// (qg::update_contact) integrates, so a rigid rotation of a pair gives delta = 0, and
// dh = -delta.n (a positive normal component opens the contact).
//
// Transpose: for contact forces f in the same local components (f.n, f.t1, f.t2), f the force
// on j, G^T f is the generalized force the contacts exert on each DOF: the net force and torque
// on every grain, and -V sigma:B_k on strain DOF k, sigma = (1/V) sum f (x) r the contact stress.
// So equilibrium under an applied stress sigma_ext is  G^T f = f_ext  with f_ext zero on the
// grains and -V sigma_ext:B_k on the strains (external_load()).
#include "quasigran/statics/network.hpp"

#include <Eigen/SparseCore>

namespace qg::statics {

using SparseMatrix = Eigen::SparseMatrix<double>;  // column major, the format CHOLMOD takes

SparseMatrix rigidity_matrix(const Network& net);

// The network's stored forces, in G's row layout (fn, ft.t1, ft.t2 per contact).
Eigen::VectorXd contact_forces(const Network& net);

// f_ext for an applied stress: 0 on grain DOFs, -V sigma_ext:B_k on strain DOFs.
Eigen::VectorXd external_load(const Network& net, const Mat3& sigma_ext);

// The residual G^T f - f_ext of the stored forces: the force-balance error on every DOF.
Eigen::VectorXd equilibrium_residual(const Network& net, const Eigen::VectorXd& f, const Mat3& sigma_ext);

}  // namespace qg::statics
