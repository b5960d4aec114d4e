#pragma once
// The scene job `static_vs_md` (data/scenes/default.toml, the README's first command): the static
// solver's regime I prediction on one equilibrium state (the triaxial path, lateral stresses
// held) beside the MD triaxial test with no contact creation (NCC) from the same state: E_m from
// the moduli against MD's initial slope, and the largest q/P difference at equal axial strain.
// Plotting is the caller's (scripts/plot_static_vs_md.py).
#include "quasigran/md/triaxial.hpp"
#include "quasigran/statics/incremental.hpp"
#include "quasigran/study/hooks.hpp"

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace qg::study {

// The job's parameters and their defaults (the scene's keys, docs/reference/scenes.md).
struct StaticVsMdSettings {
  std::string state = "data/states/A-1-100000.state";
  double q_max = 0.8;     // [static]: end of the static path, q/P
  double dq = 0.05;       // [static]: q/P per increment
  double inertia = 1e-5;  // [md]: inertia number of the NCC test
  double zeta = 0.7;      // [md]: its normal damping
  std::string out = "results/default";
};

// q/P of the first loading branch (branch 0) of an MD test at axial strain `eps_a`, linearly
// interpolated between the rows around it; NaN outside that branch's range.
double md_q_at(const std::vector<md::TriaxialRow>& rows, double eps_a);

// MD's initial slope: the initial tangent modulus of the test's summary (md::TriaxialResult::
// summary, a least-squares slope of q against eps_a at the start of the first branch); NaN when
// the test has none.
double md_initial_slope(const md::TriaxialResult& md);

// The comparison of a static path with an MD curve.
struct Agreement {
  double E_m = 0;              // the static moduli's
  double md_slope = 0;         // MD's initial tangent modulus (NaN when MD has none)
  double ratio = 0;            // E_m / md_slope
  double max_abs_q_difference = 0;  // max over the path's records of |q/P MD - q/P static|
  double at_q_over_P = 0;      // the static q/P where it is largest (0 when no record compares)
};
// Records outside MD's first loading branch are left out; the first record of the largest
// difference wins ties.
Agreement compare_static_md(double E_m, double md_slope, const std::vector<statics::IncrementRecord>& path,
                            const std::vector<md::TriaxialRow>& md_rows);

struct StaticVsMdResult {
  statics::PathResult path;    // the static path (OUT/static.csv)
  md::TriaxialResult md;       // the NCC test (OUT/md_ncc.csv)
  double md_inertia = 0, md_strain_max = 0;
  Agreement agreement;
  nlohmann::json report;       // OUT/static_vs_md.json
  std::string out;             // OUT, the settings' output directory
  bool reached_q_max() const { return path.end == statics::PathEnd::ReachedQmax; }
};

// Runs both and writes OUT/static.csv, OUT/md_ncc.csv, OUT/static_vs_md.json. The MD test runs
// to 1.05 x the static path's last axial strain. Progress events (events.hpp): stage
// "static_vs_md" (events "static", "md"), "static path", "triax".
StaticVsMdResult run_static_vs_md(const StaticVsMdSettings& s, const Hooks& hooks);

}  // namespace qg::study
