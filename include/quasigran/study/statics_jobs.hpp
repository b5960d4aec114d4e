#pragma once
// The static solver's commands as library jobs, shared by the command-line tool and the Python
// module: `moduli` and `static` (the quasistatic path). Each job has an Options struct whose
// fields are the command's long options (--q-max -> q_max) with the solver's defaults (its
// Settings), checks them (qg::Error naming the option), runs the solver and writes the files the
// options ask for. The result holds the solver's result, `summary` (exactly what the CLI prints
// with --json or writes as .json) and, for the path, its CSV columns.
#include "quasigran/core/state.hpp"
#include "quasigran/statics/incremental.hpp"
#include "quasigran/statics/moduli.hpp"
#include "quasigran/study/hooks.hpp"
#include "quasigran/study/table.hpp"

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace qg::study {

// quasigran moduli STATE [--diagonal] [--regularization R]
struct ModuliOptions {
  bool diagonal = false;  // normal strains only (no shear DOFs)
  double regularization = statics::CondensationSettings{}.regularization;  // in [0, 1e-3]
};

struct ModuliJobResult {
  statics::ModuliResult result;
  nlohmann::json summary;
  // The CLI's exit status: 2 when C has a mechanism, else 0.
  int exit_status = 0;
};

// Refuses a state out of equilibrium, and a grain stiffness that cannot be condensed (Error).
ModuliJobResult run_moduli(const State& state, const ModuliOptions& options, const Hooks& hooks = {});

// quasigran static STATE [options]
struct StaticPathOptions {
  std::string path = "triaxial";   // loading path (triaxial)
  std::string control = statics::PathSettings{}.control == statics::PathControl::Stress ? "stress" : "strain";
  double q_max = statics::PathSettings{}.q_max;
  double dq = 0;                   // q/P per increment; 0: q_max / increments, or the solver's dq
  int increments = 0;              // increments to q_max (stress control); 0: by dq
  double deps = statics::PathSettings{}.deps;
  std::vector<double> unload_at;   // q/P turning points, each below q_max
  bool stress_only = !statics::PathSettings{}.strain_takeover;
  double tolerance = statics::PathSettings{}.tolerance;  // in [1e-14, 1e-4]
  int max_increments = statics::PathSettings{}.max_increments;
  long relax_steps = statics::PathSettings{}.relax_steps;
  double relax_inertia = statics::PathSettings{}.relax_inertia;  // >= 0; 0: the strain at once
  int law_substeps = statics::PathSettings{}.law_substeps;  // the law over an increment in this many steps
  // GMRES's: auto, cholmod (factor) or amg (hypre BoomerAMG), as statics::to_string spells them
  std::string preconditioner = statics::to_string(statics::PathSettings{}.preconditioner);
  std::string crossing = "md";     // snap-throughs: md (relaxation) or energy (Ipopt minimizer)
  bool stability = statics::PathSettings{}.stability;  // test each accepted tangent (PathSettings)
  std::string out;                 // CSV of the path, and its .json summary beside it
  std::string state_out;           // the state of the last accepted increment
};

struct StaticPathJobResult {
  statics::PathResult result;
  statics::PathSettings settings;  // what ran (no callbacks)
  nlohmann::json summary;          // the .json summary (with "rigid_capacity" when checked)
  Table records;                   // the CSV's columns
  // The CLI's exit status: 0 when the path reached q_max, else 2.
  int exit_status = 0;
};

// The solver's settings for these options (checked; Error naming the option otherwise).
statics::PathSettings path_settings(const StaticPathOptions& options);
// Runs the path; progress events have "stage": "static path" and the fields of
// statics::PathProgress. Stopped through hooks.stop, it still writes out / state_out.
StaticPathJobResult run_static_path(const State& state, const StaticPathOptions& options, const Hooks& hooks = {});

// Where `out` puts the .json summary: its stem (without .csv) + ".json".
std::string summary_path(const std::string& csv_path);

}  // namespace qg::study
