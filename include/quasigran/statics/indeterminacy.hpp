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
#include "quasigran/statics/rigidity.hpp"

#include <Eigen/Core>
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
  enum class Info { Success, NotComputed, NumericalIssue };
  ForceIndeterminacy() = default;
  explicit ForceIndeterminacy(const IndeterminacySettings& s) : settings_(s) {}
  ForceIndeterminacy& compute(const Network& net, const std::vector<Vec3>& slip = {});
  Info info() const { return info_; }
  const std::string& message() const { return message_; }
  const IndeterminacyCounts& counts() const { return counts_; }

 private:
  IndeterminacySettings settings_;
  Info info_ = Info::NotComputed;
  std::string message_;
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

}  // namespace qg::statics
