// Tests of the scene jobs' arithmetic (study/static_vs_md.hpp, study/triax_study.hpp) on
// hand-made curves and settings with known answers, of a study that keeps finished runs, and of
// the progress events' round trip (study/events.hpp), and of the MD jobs' option checks
// (study/md_jobs.hpp: the one message the CLI and Python give).
#include "quasigran/core/types.hpp"
#include "quasigran/study/events.hpp"
#include "quasigran/study/md_jobs.hpp"
#include "quasigran/study/static_vs_md.hpp"
#include "quasigran/study/triax_study.hpp"

#include "error_of.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <unistd.h>

using namespace qg;
namespace fs = std::filesystem;

namespace {

// An MD first loading branch on q/P = slope * eps_a at eps_a = 0, step, 2 step, ... (n rows),
// then `reversed` rows of branch 1 going back down.
std::vector<md::TriaxialRow> md_line(double slope, double step, int n, int reversed = 0) {
  std::vector<md::TriaxialRow> rows;
  for (int k = 0; k < n + reversed; ++k) {
    md::TriaxialRow r{};
    r.eps_a = (k < n ? k : 2 * (n - 1) - k) * step;
    r.q_over_p = k < n ? slope * r.eps_a : slope * (n - 1) * step - 3 * slope * (k - n + 1) * step;
    r.branch = k < n ? 0 : 1;
    rows.push_back(r);
  }
  return rows;
}

statics::IncrementRecord record(double eps_a, double q_over_P) {
  statics::IncrementRecord r;
  r.eps_a = eps_a;
  r.q_over_P = q_over_P;
  return r;
}

}  // namespace

TEST(StaticVsMd, MdQAtInterpolatesTheFirstLoadingBranchOnly) {
  const auto rows = md_line(2000, 1e-4, 11, 5);  // q/P = 2000 eps_a up to eps_a = 1e-3, then back
  EXPECT_DOUBLE_EQ(study::md_q_at(rows, 2.5e-4), 0.5);
  EXPECT_DOUBLE_EQ(study::md_q_at(rows, 1e-3), 2.0);
  EXPECT_DOUBLE_EQ(study::md_q_at(rows, 0), 0.0);
  EXPECT_TRUE(std::isnan(study::md_q_at(rows, 1.2e-3)));  // past the branch (branch 1 not used)
  EXPECT_TRUE(std::isnan(study::md_q_at(rows, -1e-5)));
  EXPECT_TRUE(std::isnan(study::md_q_at({}, 1e-4)));
}

TEST(StaticVsMd, LargestDifferenceAndModulusRatio) {
  const auto rows = md_line(2000, 1e-4, 11);
  // Static q/P off the MD line by +0.01, -0.03, +0.02; the last record lies past MD's range.
  const std::vector<statics::IncrementRecord> path = {record(0, 0), record(2e-4, 0.41), record(5e-4, 0.97),
                                                      record(8e-4, 1.62), record(2e-3, 9.0)};
  const study::Agreement a = study::compare_static_md(4.5e8, 5e8, path, rows);
  EXPECT_NEAR(a.max_abs_q_difference, 0.03, 1e-12);
  EXPECT_EQ(a.at_q_over_P, 0.97);
  EXPECT_DOUBLE_EQ(a.ratio, 0.9);
  EXPECT_EQ(a.E_m, 4.5e8);
  // Ties (exact in binary: q/P = eps_a at eps_a = 0, 0.25, ..., 1): the first record wins.
  const auto tie = study::compare_static_md(1, 1, {record(0.25, 0.5), record(0.5, 0.25)}, md_line(1, 0.25, 5));
  EXPECT_EQ(tie.max_abs_q_difference, 0.25);
  EXPECT_EQ(tie.at_q_over_P, 0.5);
  // No MD slope: the ratio is NaN (null in static_vs_md.json); no record to compare: 0 at 0.
  const auto none = study::compare_static_md(4.5e8, std::nan(""), {record(5e-3, 1)}, rows);
  EXPECT_TRUE(std::isnan(none.ratio));
  EXPECT_EQ(none.max_abs_q_difference, 0.0);
  EXPECT_EQ(none.at_q_over_P, 0.0);
}

TEST(StaticVsMd, MdInitialSlopeOfALinearCurve) {
  // q = E eps_a with E = 4.8e8 Pa at P = 1e5 Pa: the summary's initial tangent modulus (what the
  // job divides E_m by) is E.
  md::TriaxialResult r;
  r.pressure = 1e5;
  r.rows = md_line(4.8e8 / 1e5, 1e-6, 200);
  EXPECT_NEAR(study::md_initial_slope(r), 4.8e8, 1e-6 * 4.8e8);
  r.rows.resize(2);
  EXPECT_TRUE(std::isnan(study::md_initial_slope(r)));
}

TEST(TriaxStudy, RunsAreTheProductInOrderWithTheirNames) {
  study::TriaxStudySettings s;
  s.protocols = {'A', 'C'};
  s.seeds = {1, 2};
  s.inertia = {1e-3, 1e-4};
  s.ncc = {false, true};
  const auto runs = study::study_runs(s);
  ASSERT_EQ(runs.size(), 16u);
  EXPECT_EQ(runs[0].name(), "A-1-100000-I0.001-zeta0.7");
  EXPECT_EQ(runs[1].name(), "A-1-100000-I0.001-zeta0.7-ncc");
  EXPECT_EQ(runs[2].name(), "A-1-100000-I0.0001-zeta0.7");
  EXPECT_EQ(runs[4].name(), "A-2-100000-I0.001-zeta0.7");
  EXPECT_EQ(runs[15].name(), "C-2-100000-I0.0001-zeta0.7-ncc");
  // One given state replaces protocols x seeds x pressures.
  s.state = "some/dir/C-1-31600.state";
  const auto from_state = study::study_runs(s);
  ASSERT_EQ(from_state.size(), 4u);
  EXPECT_EQ(from_state[0].name(), "C-1-31600-I0.001-zeta0.7");
  EXPECT_EQ(from_state[3].name(), "C-1-31600-I0.0001-zeta0.7-ncc");
  s.state.clear();
  s.protocols = {'B'};
  EXPECT_THROW(study::study_runs(s), Error);
}

TEST(TriaxStudy, LadderUpToAPressure) {
  const std::vector<double> ladder{10e3, 31.6e3, 100e3, 316e3, 1e6};
  EXPECT_EQ(study::ladder_to(ladder, 100e3), (std::vector<double>{10e3, 31.6e3, 100e3}));
  EXPECT_EQ(study::ladder_to(ladder, 10e3), (std::vector<double>{10e3}));
  EXPECT_EQ(study::ladder_to(ladder, 1e6), ladder);
  try {
    study::ladder_to(ladder, 50e3);
    FAIL() << "50 kPa is not on the ladder";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("is not on the preparation ladder"), std::string::npos);
  }
  EXPECT_THROW(study::ladder_to(ladder, 5e3), Error);
}

TEST(TriaxStudy, FinishedRunsAreKeptAndAStopLeavesAnIndex) {
  const fs::path out = fs::path(::testing::TempDir()) / ("qg_triax_study_" + std::to_string(::getpid()));
  fs::remove_all(out);
  study::TriaxStudySettings s;
  s.out = out.string();
  s.seeds = {1, 2};
  s.title = "kept runs";
  fs::create_directories(out / "runs");
  for (const auto& run : study::study_runs(s)) {  // results of both runs exist: nothing runs
    std::ofstream(out / "runs" / (run.name() + ".csv")) << "time\n";
    std::ofstream(out / "runs" / (run.name() + ".summary.json")) << R"({"peak_q_over_P": 0.5})";
  }
  std::vector<nlohmann::json> events;
  study::Hooks hooks;
  hooks.on_progress = [&](const nlohmann::json& e) { events.push_back(e); };
  const auto r = study::run_triax_study(s, hooks);
  EXPECT_FALSE(r.stopped);
  EXPECT_EQ(r.runs, 2u);
  EXPECT_EQ(r.done, 2u);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[1], (nlohmann::json{{"stage", "study"}, {"kind", "kept"}, {"run", 2}, {"runs", 2},
                                       {"name", "A-2-100000-I0.001-zeta0.7"}}));
  std::ifstream in(r.index_path);
  const auto index = nlohmann::json::parse(in);
  EXPECT_EQ(index, r.index);
  EXPECT_EQ(index["title"], "kept runs");
  EXPECT_EQ(index["plot_strain_max"], 0.05);
  EXPECT_EQ(index["runs"][1]["csv"], "runs/A-2-100000-I0.001-zeta0.7.csv");
  EXPECT_EQ(index["runs"][1]["summary"]["peak_q_over_P"], 0.5);
  // Stopped before the first run: an empty index, reported as stopped.
  std::atomic<bool> stop{true};
  hooks.stop = &stop;
  const auto stopped = study::run_triax_study(s, hooks);
  EXPECT_TRUE(stopped.stopped);
  EXPECT_EQ(stopped.done, 0u);
  EXPECT_TRUE(stopped.index["runs"].empty());
  fs::remove_all(out);
}

TEST(SceneEvents, ReportsRoundTripThroughJson) {
  md::Progress p;
  p.steps = 12000;
  p.time = 1.25e-3;
  p.pressure = 99e3;
  p.contacts = 1484;
  p.equilibrium.force = 3e-4;
  p.equilibrium.kinetic_tol = 2e-8;
  const auto e = study::events::md_progress("compress", p);
  EXPECT_EQ(e["stage"], "compress");
  EXPECT_EQ(md::format_progress(study::events::md_progress_of(e)), md::format_progress(p));
  md::PrepareStage st;
  st.kind = md::PrepareStage::Kind::Mixed;
  st.protocol = 'C';
  st.seed = 4;
  st.collisions_per_grain = 50.5;
  EXPECT_EQ(md::format_prepare_stage(study::events::prepare_stage_of(study::events::prepare_stage(st))),
            md::format_prepare_stage(st));
  md::TriaxialProgress tp;
  tp.eps_a = 1e-3;
  tp.q_over_p = 0.4;
  tp.seconds_left = 12;
  EXPECT_EQ(md::format_triaxial_progress(
                study::events::triaxial_progress_of(study::events::triaxial_progress(tp))),
            md::format_triaxial_progress(tp));
  statics::PathProgress pp;
  pp.increment = 7;
  pp.q_over_P = 0.35;
  pp.n_open = 3;
  const auto back = study::events::path_progress_of(study::events::path_progress(pp));
  EXPECT_EQ(back.increment, 7u);
  EXPECT_EQ(back.q_over_P, 0.35);
  EXPECT_EQ(back.n_open, 3);
  EXPECT_EQ(back.seconds_left, -1);
}

TEST(MdJobOptions, BadValuesAreRefusedBeforeTheRunNamingTheOption) {
  using qg::tests::error_of;
  study::GasOptions g;
  g.grains = 1;
  EXPECT_EQ(error_of([&] { study::run_gas(g); }), "--grains: value must be in [2, 100000000] (got 1)");
  g = {};
  g.solid_fraction = 0.5;
  EXPECT_EQ(error_of([&] { study::run_gas(g); }), "--solid-fraction: value must be in [1e-06, 0.4] (got 0.5)");
  g = {};
  g.diameter = 1e-3;
  g.size_distribution = "uniform:0.7e-3:1.3e-3";
  EXPECT_EQ(error_of([&] { study::run_gas(g); }),
            "--diameter excludes --size-distribution (equal spheres, or a size distribution)");
  g.diameter = -1e-3;
  EXPECT_EQ(error_of([&] { study::run_gas(g); }), "--diameter: value must be positive (got -0.001)");

  // compress and triax check before they touch the (here empty) state
  const std::string out = (fs::temp_directory_path() / "qg-md-options-never-written.state").string();
  study::CompressOptions c;
  EXPECT_EQ(error_of([&] { study::run_compress(State{}, c); }), "--out is required");
  c.out = out;
  c.dt_safety = 0.9;
  EXPECT_EQ(error_of([&] { study::run_compress(State{}, c); }), "--dt-safety: value must be in [0.0001, 0.5] (got 0.9)");
  c = {};
  c.out = out;
  c.mu = -0.1;
  EXPECT_EQ(error_of([&] { study::run_compress(State{}, c); }), "--mu: value must be non-negative (got -0.1)");
  c.mu = 0;  // a value, not "the state's"
  c.max_steps = 0;
  EXPECT_EQ(error_of([&] { study::run_compress(State{}, c); }), "--max-steps: value must be positive (got 0)");
  EXPECT_FALSE(fs::exists(out));

  study::TriaxOptions t;
  t.strain_max = 0.6;
  EXPECT_EQ(error_of([&] { study::run_triax(State{}, "", t); }), "--strain-max: value must be in [1e-09, 0.5] (got 0.6)");
  t = {};
  t.inertia = 0;
  EXPECT_EQ(error_of([&] { study::run_triax(State{}, "", t); }), "--inertia: value must be in [1e-07, 1] (got 0)");
  t = {};
  t.zeta = 1.5;
  EXPECT_EQ(error_of([&] { study::run_triax(State{}, "", t); }), "--zeta: value must be in [0, 1] (got 1.5)");
  t = {};
  t.pressure = -5;
  EXPECT_EQ(error_of([&] { study::run_triax(State{}, "", t); }),
            "--pressure: value must be positive (or 0: the state's mean stress) (got -5)");

  study::PrepareOptions p;
  p.out = (fs::temp_directory_path() / "qg-md-options-never-made").string();
  p.pressures = {1e5, -5};
  EXPECT_EQ(error_of([&] { study::run_prepare(p); }), "--pressures: value must be positive (got -5)");
  EXPECT_FALSE(fs::exists(p.out));
}
