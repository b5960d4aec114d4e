#pragma once
// Force indeterminacy of a contact network (SPEC §6): how many independent self-stresses the
// network carries (h) and how many independent motions it leaves free (k), for given contact
// statuses; and how far the stored forces sit from their Coulomb bounds (mobilization).
//
// The equilibrium matrix A (dofs x unknowns) maps the force unknowns to the generalized forces
// on the DOFs, A = G^T S, G the rigidity matrix (statics/rigidity.hpp) and S the matrix that
// expands the unknowns into (fn, ft.t1, ft.t2) per contact:
//   sticking:     3 unknowns (fn, ft1, ft2), S = I;
//   sliding:      1 unknown fn, force fn (n + mu s), s the known unit slip direction of ft;
//   frictionless: 1 unknown fn (G has a single row for it);
//   open:         nothing.
// Equations: force (and, with friction, torque) balance of every active grain, plus the
// macroscopic stress rows when the network has strain DOFs. With rank r = rank(A):
//   h = unknowns - r   (dimension of the self-stresses: A f = 0),
//   k = dofs - r       (dimension of the mechanisms:    A^T q = 0),
// so h - k = unknowns - dofs exactly. The trivial mechanisms are counted apart: the 3 rigid
// translations of a periodic packing, and with friction the free spin of every grain with
// exactly 2 force-carrying contacts (about the line through its two contact points).
// Rows of A for torques and stresses are divided by the mean diameter so that all entries are
// O(1): the rank tolerance then means the same thing in every row.
#include "quasigran/core/progress.hpp"
#include "quasigran/core/solver_info.hpp"
#include "quasigran/statics/rigidity.hpp"

#include <Eigen/Core>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace qg::statics {

// Column layout of A: the unknowns of each contact, in network order.
struct UnknownLayout {
  std::vector<int> first;  // per network contact: first unknown, -1 when open
  int size = 0;
};
UnknownLayout unknown_layout(const Network& net);

// Unit slip direction of a sliding contact: its stored ft / |ft| unless set in slip.
// slip: per network contact, a zero vector when not given. Throws qg::Error for a sliding
// contact with neither a slip direction nor a tangential force.
Vec3 slip_direction(const Network& net, int contact, const std::vector<Vec3>& slip);

// A = G^T S with torque and stress rows scaled by 1 / mean diameter (see above).
SparseMatrix equilibrium_matrix(const Network& net, const std::vector<Vec3>& slip = {});

struct IndeterminacySettings {
  // Rank tolerance of SuiteSparseQR; negative: its default 20 (m + n) eps max column norm.
  double rank_tolerance = -1;
  // Stage "rank": done 0 of total 1 before the QR, 1 of 1 after it (value: the rank).
  ProgressCallback progress;
};

struct IndeterminacyCounts {
  int grains = 0;  // active grains N*
  int sticking = 0, sliding = 0, frictionless = 0, open = 0;
  int unknowns = 0, dofs = 0, rank = 0;
  int h = 0, k = 0;
  int translations = 0, free_spins = 0;  // trivial mechanisms
  int trivial() const { return translations + free_spins; }
  int nontrivial_mechanisms() const { return k - trivial(); }
  double h_per_grain() const { return grains ? double(h) / grains : 0; }
  double h_per_dof() const { return dofs ? double(h) / dofs : 0; }
  double tolerance = 0;  // the rank tolerance SuiteSparseQR used
  double seconds = 0;    // wall time of the factorization
};
nlohmann::json to_json(const IndeterminacyCounts& c);

// Eigen-like solver object: compute(), then info() and counts().
class ForceIndeterminacy {
 public:
  ForceIndeterminacy() = default;
  explicit ForceIndeterminacy(const IndeterminacySettings& s) : settings_(s) {}
  ForceIndeterminacy& compute(const Network& net, const std::vector<Vec3>& slip = {});
  // Success, or NumericalIssue (SuiteSparseQR failed, or the rank leaves fewer mechanisms than
  // the trivial ones: too small a rank tolerance), with the message saying which.
  // seconds: the factorization (IndeterminacyCounts::seconds); iterations: 0 (a direct method).
  const SolverInfo& info() const { return info_; }
  const IndeterminacyCounts& counts() const { return counts_; }

 private:
  IndeterminacySettings settings_;
  SolverInfo info_;
  IndeterminacyCounts counts_;
};

// Rank of a sparse matrix by SuiteSparseQR (of whichever of M, M^T is taller). tol < 0: default.
// used_tol receives the tolerance SPQR applied. Throws qg::Error when SPQR fails.
int sparse_rank(const SparseMatrix& M, double tol = -1, double* used_tol = nullptr);

// Trivial mechanisms of the network with its current statuses.
int free_spin_count(const Network& net);

// Contact statuses from a file: one line per contact of the State (State::contacts order),
// `sticking`, `sliding [sx sy sz]`, `frictionless` or `open`; blank lines and lines starting
// with '#' are skipped. A slip direction, when given, must be non-zero (it is normalised).
struct StatusList {
  std::vector<ContactStatus> status;  // per State contact
  std::vector<Vec3> slip;             // per State contact, zero when not given
};
StatusList read_statuses(const std::string& path);
// Applies statuses to a network (rattler contacts are skipped) and returns the slip vector in
// network order, ready for equilibrium_matrix. Throws qg::Error for a count mismatch, a
// frictional status on a frictionless material, or a non-open status on a contact that the
// network found not carrying force (it has no force to be indeterminate about).
std::vector<Vec3> apply_statuses(Network& net, std::size_t state_contacts, const StatusList& list);

// Friction mobilization |ft| / (mu fn) of the force-carrying contacts of a frictional network,
// and the distance of each stored force from the boundary of its Coulomb cone
// {fn >= 0, |ft| <= mu fn}: (mu fn - |ft|) / sqrt(1 + mu^2) (Euclidean, in force space),
// in units of the mean normal force. The smallest of these distances is a lower bound on the
// radius of the largest ball of admissible force states (in the equilibrium subspace) around
// the stored forces.
struct Mobilization {
  std::vector<double> edges;          // bins + 1 edges on [0, 1]
  std::vector<std::size_t> counts;    // per bin; the last bin holds m = 1 (sliding) contacts
  std::size_t contacts = 0, above_one = 0;  // above_one: m > 1 + 1e-9 (should be 0)
  double mean = 0, max = 0;
  double fraction_at_limit = 0;       // m >= 1 - 1e-6
  double min_distance = 0, mean_distance = 0;  // cone distances / <fn>
};
Mobilization mobilization(const Network& net, int bins = 20);
nlohmann::json to_json(const Mobilization& m);

// --- distance of the stored forces from the boundary of the admissible set -----------------------
//
// The admissible force states of the network (for its statuses) are
//   F = { f : A f = f_ext,  f_c in K_c for every contact },
// K_c the Coulomb cone {fn >= 0, |ft| <= mu fn} of a sticking contact, {fn >= 0} for a sliding
// (its force fn (n + mu s) stays on the cone along the known slip) or frictionless one. The stored
// forces f0 satisfy the equilibrium equations, so F - f0 lives in the self-stress space
// null(A). The distance from f0 to the boundary of F, within the affine equilibrium subspace, is
//   r = min_c r_c,  r_c = min { |d| : A d = 0, f0_c + d_c on the boundary of K_c },
// with |d| the Euclidean norm of the contact-force vector (sum over contacts of |d_c|^2, a
// sliding unknown fn counting fn sqrt(1 + mu^2), the length of its force). With P the orthogonal
// projector onto the self-stresses and P_cc its diagonal block at c (3x3 or 1x1),
//   r_c^2 = min over p on the boundary of K_c, p - f0_c in range(P_cc), of (p - f0_c)^T P_cc^+ (p - f0_c)
// (the least-norm self-stress with block v at c is P E_c P_cc^+ v, of norm^2 v^T P_cc^+ v).
// P_cc = 0: the force of c is the same in every admissible state (determined, r_c infinite).
// Since the eigenvalues of P_cc are <= 1, r_c >= the Euclidean distance of f0_c from the
// boundary of K_c, (mu fn - |ft|) / sqrt(1 + mu^2) for a sticking contact, with equality only
// when the self-stress space holds a self-stress localised at c along the cone's normal.
//
// P_cc = I - (Q1)_c (Q1)_c^T with Q1 an orthonormal basis of range(A^T): from the rank-revealing
// SuiteSparseQR factorization A^T E = Q R (the squeezed R: R11 = R(0:r, 0:r) upper triangular,
// rank r as for the counts), Q1 = A^T E_1 R11^-1, so (Q1)_c^T = R11^-T (E_1^T A e_c): one sparse
// triangular solve with a sparse right-hand side per contact (Gilbert-Peierls: only the reach of
// the contact's DOFs in the graph of R11^T is touched). The columns of A are scaled first by the
// force-norm weights above (a row scaling of A, as the torque rows' 1/d, does not change P).
struct BoundaryDistanceSettings {
  double rank_tolerance = -1;     // SuiteSparseQR tolerance (as IndeterminacySettings)
  double block_tolerance = 1e-10; // eigenvalues of P_cc below this are zero (P's are 0 or 1)
  int angle_samples = 256;        // scan of the cone boundary before the golden-section refinement
  bool keep_blocks = false;       // keep every P_cc (tests)
  // false: evaluate r_c in increasing order of the per-contact cone distance (a lower bound on
  // r_c) and stop when that bound reaches the best r_c: the exact minimum at a fraction of the
  // cost. true: every force-carrying contact (statistics of r_c).
  bool all_contacts = false;
  // Stage "boundary distance: QR" (done 0 of 1) before the factorization, then
  // "boundary distance: contacts" after each evaluated contact: done of total = the
  // force-carrying contacts, value = the smallest r_c so far [N].
  ProgressCallback progress;
};

struct ContactBoundaryDistance {
  int contact = -1;        // network contact index (state_index: net.contacts[contact].state_index)
  int unknowns = 0;        // 3 sticking, 1 sliding or frictionless
  int block_rank = 0;      // rank of P_cc; 0: force determined, distance infinite
  double trace = 0;        // tr P_cc: the contact's share of the self-stress space (sum over contacts = h)
  double distance = 0;     // r_c [N], INFINITY when determined
  double cone_distance = 0;// Euclidean distance of f0_c from the boundary of K_c [N]
  Eigen::Vector3d target = Eigen::Vector3d::Zero();  // the closest boundary point p (weighted unknowns)
};

struct BoundaryDistanceResult {
  std::vector<ContactBoundaryDistance> contacts;  // evaluated contacts, by increasing cone distance
  std::vector<Eigen::Matrix3d> blocks;            // P_cc per entry of contacts (keep_blocks)
  int rank = 0, h = 0;                            // rank of A and self-stress dimension
  int argmin = -1;                                // index into contacts of the smallest r_c (-1: all infinite)
  double distance = INFINITY;                     // r = min r_c [N]
  double cone_distance = INFINITY;                // min over contacts of the per-contact distance [N]
  int cone_contact = -1;                          // network contact of that minimum
  int carrying = 0;                               // force-carrying contacts (contacts.size() <= carrying)
  int determined = 0;                             // evaluated contacts with P_cc = 0
  double mean_fn = 0;                             // <fn> over the force-carrying contacts [N]
  double a2p = 0;                                 // (mean diameter)^2 x mean contact pressure [N]
  double trace_sum = 0;                           // sum of tr P_cc (= h up to round-off)
  double seconds_qr = 0, seconds_blocks = 0;
  long factor_nonzeros = 0;                       // nnz of R11
  double mean_reach = 0;                          // mean number of R11 columns a contact's solve touches
};
nlohmann::json to_json(const BoundaryDistanceResult& r);

namespace detail {
struct BoundaryFactor;  // the factorization kept for minimizing_self_stress
}

class AdmissibleBoundaryDistance {
 public:
  AdmissibleBoundaryDistance();
  explicit AdmissibleBoundaryDistance(const BoundaryDistanceSettings& s);
  ~AdmissibleBoundaryDistance();
  AdmissibleBoundaryDistance(const AdmissibleBoundaryDistance&) = delete;
  AdmissibleBoundaryDistance& operator=(const AdmissibleBoundaryDistance&) = delete;
  // The stored forces of net (fn, ft per contact) are f0.
  AdmissibleBoundaryDistance& compute(const Network& net, const std::vector<Vec3>& slip = {});
  // Success, or NumericalIssue (the ordering or the QR factorization failed), with the message
  // saying which. iterations: the contacts evaluated; seconds: QR and contacts.
  const SolverInfo& info() const { return info_; }
  const BoundaryDistanceResult& result() const { return result_; }
  // The least-norm self-stress d that takes contact entry k (index into result().contacts) to its
  // closest boundary point, as contact forces in G's row layout (fn, ft.t1, ft.t2 per contact, a
  // sliding contact's ft along its slip): f0 + d is the boundary point. Zero when determined.
  Eigen::VectorXd minimizing_self_stress(int k) const;

 private:
  BoundaryDistanceSettings settings_;
  SolverInfo info_;
  BoundaryDistanceResult result_;
  std::unique_ptr<detail::BoundaryFactor> factor_;
};

// The point-to-boundary problem of one contact, in weighted unknown coordinates (exposed for the
// tests): y0 inside the cone {y_0 >= 0, |(y_1, y_2)| <= mu y_0} (3 unknowns) or y0 > 0 (1
// unknown), P the block P_cc; returns r_c (INFINITY when P has rank 0 or no boundary point is
// reachable) and the closest boundary point in *target.
double cone_boundary_distance(const Eigen::Vector3d& y0, const Eigen::Matrix3d& P, int unknowns, double mu,
                              double block_tolerance, int samples, Eigen::Vector3d* target, int* block_rank);

}  // namespace qg::statics
