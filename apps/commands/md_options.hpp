#pragma once
// The command-line options of the MD jobs (gas, compress, prepare, triax), bound to the fields of
// their qg::study::<Name>Options. CLI11 only reads the words: the jobs check the values
// (src/study/option_checks.hpp), so the CLI and the Python module, which sets the same fields
// from keyword arguments, refuse a bad value with the same message. The defaults are the
// Options' own (no literal here).
#include "quasigran/study/md_jobs.hpp"

#include <CLI/CLI.hpp>

#include <string>

namespace qg::cli {

inline void add_gas_options(CLI::App* cmd, study::GasOptions& a) {
  static_assert(md::GasSettings{}.diameter == 1e-3, "the --diameter help below gives the default diameter");
  cmd->add_option("--grains", a.grains, "number of grains");
  cmd->add_option("--solid-fraction", a.solid_fraction, "solid fraction (<= 0.4)");
  cmd->add_option("--seed", a.seed, "random seed");
  cmd->add_option("--diameter", a.diameter, "grain diameter [m] (equal spheres; default 1 mm)");
  cmd->add_option("--size-distribution", a.size_distribution,
                  "uniform:DMIN:DMAX (uniform in diameter) or bidisperse:D1:D2:X1 (number fraction X1 of D1) "
                  "[m]; default: equal spheres of --diameter");
}

inline void add_compress_options(CLI::App* cmd, study::CompressOptions& a) {
  cmd->add_option("--pressure", a.pressure, "target isotropic pressure [Pa]");
  cmd->add_option("--mu", a.mu, "friction coefficient during the compression (default: the state's)");
  cmd->add_option("--zeta", a.zeta, "normal damping, fraction of critical (default: the state's)");
  cmd->add_option("--max-steps", a.max_steps, "step budget");
  cmd->add_option("--control-inertia", a.control_inertia, "largest controlled strain rate, as an inertia number");
  cmd->add_option("--control-gain", a.control_gain, "gain of the stress control");
  cmd->add_option("--dt-safety", a.dt_safety, "time step as a fraction of sqrt(m/KN_max)");
  cmd->add_flag("--ncc", a.ncc, "no contact creation: keep the initial contact list");
}

inline void add_prepare_options(CLI::App* cmd, study::PrepareOptions& a) {
  // md::PrepareSettings::sizes: equal spheres of md::GasSettings::diameter.
  static_assert(md::GasSettings{}.diameter == 1e-3, "the --size-distribution help below gives the gas's diameter");
  cmd->add_option("--protocol", a.protocol, "A (frictionless assembly) or C (A dilated, mixed, frictional)");
  cmd->add_option("--grains", a.grains, "number of grains");
  cmd->add_option("--seeds,--seed", a.seeds, "seeds: 3, 1-5 or 1,4,7");
  cmd->add_option("--pressures", a.pressures, "increasing pressures [Pa]")->delimiter(',');
  cmd->add_option("--max-steps", a.max_steps, "step budget per compression stage");
  cmd->add_option("--size-distribution", a.size_distribution,
                  "protocol A's gas: uniform:DMIN:DMAX or bidisperse:D1:D2:X1 [m] (default: equal spheres, 1 mm)");
}

inline void add_triax_options(CLI::App* cmd, study::TriaxOptions& a) {
  cmd->add_option("--inertia", a.inertia, "inertia number of the axial strain rate");
  cmd->add_option("--strain-max", a.strain_max, "axial strain where the test ends");
  cmd->add_option("--reverse-at", a.reverse_at, "axial strains of load reversals (alternating)")->delimiter(',');
  cmd->add_option("--pressure", a.pressure, "lateral stress [Pa] (default: the state's pressure)");
  cmd->add_option("--zeta", a.zeta, "normal damping, fraction of critical (default: the state's)");
  cmd->add_option("--mu", a.mu, "friction coefficient (default: the state's)");
  cmd->add_flag("--ncc", a.ncc, "no contact creation: only the initial contacts interact");
  cmd->add_option("--record-strain", a.record_strain, "axial strain between CSV rows");
  cmd->add_option("--control-bandwidth", a.control_bandwidth, "lateral stress control bandwidth");
  cmd->add_option("--max-steps", a.max_steps, "step budget");
  cmd->add_option("--out", a.out, "CSV output (the summary goes to OUT's stem + .summary.json)");
  cmd->add_option("--state-out", a.state_out, "write the final state here");
  cmd->add_option("--state-at-reversal", a.state_at_reversal,
                  "write the state at each load reversal K to PREFIX-K.state (list: PREFIX.index.csv)");
  cmd->add_option("--save-states-every", a.save_states_every,
                  "write the state every this much axial strain travelled (needs --save-states-prefix)");
  cmd->add_option("--save-states-at", a.save_states_at,
                  "write the state where eps_a first passes each of these (increasing) values")
      ->delimiter(',');
  cmd->add_option("--save-states-prefix", a.save_states_prefix,
                  "path snapshots go to PREFIX-NNNN.state, listed in PREFIX.index.csv");
  cmd->add_option("--relax-saved-states", a.relax_saved_states,
                  "also write a copy of each saved state relaxed at fixed axial strain (max MD steps), "
                  "PREFIX-....relaxed.state, for the static solver");
}

}  // namespace qg::cli
