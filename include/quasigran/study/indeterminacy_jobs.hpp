#pragma once
// Force indeterminacy (SPEC §6) and the rigid-grain capacity as library jobs, shared by the
// command-line tool (`indeterminacy`, `capacity`) and the Python module. Options: the commands'
// long options (--block-tol -> block_tol), the solvers' defaults; checked with qg::Error naming
// the option. Each job writes the files its options ask for; `summary` is what --json prints.
// The indeterminacy CSV has text columns (state, statuses), so it is written from the rows, not
// from a study::Table.
#include "quasigran/core/state.hpp"
#include "quasigran/statics/capacity.hpp"
#include "quasigran/statics/indeterminacy.hpp"
#include "quasigran/study/hooks.hpp"

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace qg::study {

// quasigran indeterminacy STATE... [options]
struct IndeterminacyOptions {
  std::vector<std::string> statuses;  // a statuses file per state (default: the states' own)
  bool all_sticking = false;          // every frictional contact sticking
  std::string stress_rows = "diagonal";  // none, diagonal, full
  double tol = statics::IndeterminacySettings{}.rank_tolerance;  // < 0: SuiteSparseQR's own
  int bins = 20;                      // mobilization histogram bins, 1 .. 10000 (statics::mobilization)
  std::string csv;                    // one row per state
  std::string mobilization;           // the mobilization histograms (JSON)
  bool no_distance = false;           // skip the boundary distance (a second QR)
  bool all_contacts = statics::BoundaryDistanceSettings{}.all_contacts;
  double block_tol = statics::BoundaryDistanceSettings{}.block_tolerance;  // 1e-16 .. 1e-2
};

struct IndeterminacyJobResult {
  std::vector<nlohmann::json> rows;  // one per state, in order
  nlohmann::json summary;            // --json: the row of a single state, else the array of rows
};

// One state: `name` is what the row's "state" key says (the CLI: its path), `statuses` a
// statuses file or "". Progress events: "stage": "indeterminacy", "state": name, and the
// library's report ("step": "rank" | "boundary distance: contacts", "done", "total", "value",
// "seconds").
nlohmann::json indeterminacy_row(const State& state, const std::string& name, const std::string& statuses,
                                 const IndeterminacyOptions& options, const Hooks& hooks = {});
// Refuses bad option values and a statuses list that does not match `states` (Error).
void check_options(const IndeterminacyOptions& options, std::size_t states);
// The summary of the rows, and the csv and mobilization files when set.
IndeterminacyJobResult finish_indeterminacy(std::vector<nlohmann::json> rows, const IndeterminacyOptions& options);
// The states read from `paths`; writes csv and mobilization when set.
IndeterminacyJobResult run_indeterminacy(const std::vector<std::string>& paths, const IndeterminacyOptions& options,
                                         const Hooks& hooks = {});
// The same on states in memory (statuses files, csv and mobilization as above).
IndeterminacyJobResult run_indeterminacy(const std::vector<const State*>& states, const std::vector<std::string>& names,
                                         const IndeterminacyOptions& options, const Hooks& hooks = {});

// quasigran capacity STATE [options]
struct CapacityOptions {
  double pressure = statics::CapacitySettings{}.pressure;  // <= 0 (default): the state's mean stress
  int ipopt_print_level = statics::CapacitySettings{}.print_level;  // 0 .. 12
  // The command's iteration limit is larger than CapacitySettings' 500, which the static path's
  // failure certificate (many calls) keeps.
  int max_iter = 3000;
  bool critical_contacts = false;  // list the critical contacts in the summary
  std::string out;                 // also write the summary, with the critical contacts, here
};

struct CapacityJobResult {
  statics::CapacityResult result;
  nlohmann::json summary;
  // Non-empty when the solver failed (not Success or Unbounded): the CLI's error message, raised
  // after the output was printed and written.
  std::string error;
};

// Progress events: "stage": "capacity", "step": "ipopt", "done" (iteration), "total" (limit),
// "value" (q/P of the iterate), "seconds".
CapacityJobResult run_capacity(const State& state, const std::string& name, const CapacityOptions& options,
                               const Hooks& hooks = {});

}  // namespace qg::study
