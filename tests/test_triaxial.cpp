// The MD triaxial test (SPEC §3): lateral stress control, the inertia number, load reversals, NCC.
#include "quasigran/analysis/packing.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/md/triaxial.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>

using namespace qg;

namespace {

State shipped_a() { return read_state(std::string(QG_DATA_DIR) + "/states/A-1-100000.state"); }

md::TriaxialSettings short_test(double strain_max) {
  md::TriaxialSettings o;
  o.inertia = 1e-4;
  o.strain_max = strain_max;
  o.progress_seconds = 0;
  return o;
}

}  // namespace

// Lateral stresses within 0.5% of P over the whole test (regime I and the start of regime II),
// while the axial stress more than doubles.
TEST(Triaxial, LateralStressesHeldAtP) {
  State s = shipped_a();
  const auto r = md::run_triaxial(s, short_test(5e-4));
  ASSERT_EQ(r.end, md::TriaxialEnd::StrainMax);
  EXPECT_TRUE(r.info.ok()) << r.info.message;
  EXPECT_GT(r.info.iterations, 0);
  double max_err = 0, max_q = 0;
  for (const auto& row : r.rows) {
    max_err = std::max({max_err, std::abs(row.sigma2 / r.pressure - 1), std::abs(row.sigma3 / r.pressure - 1)});
    max_q = std::max(max_q, row.q_over_p);
  }
  EXPECT_LT(max_err, 5e-3);
  EXPECT_GT(max_q, 0.8);
  EXPECT_NEAR(r.pressure, 1e5, 1e2);
  // eps_v follows from the lateral strains: in regime I the packing contracts.
  EXPECT_GT(r.rows.back().eps_v, 0);
}

// The inertia number measured from the recorded axial strain and time is the one asked for.
TEST(Triaxial, MeasuredInertiaEqualsRequested) {
  State s = shipped_a();
  auto o = short_test(2e-4);
  o.inertia = 3e-4;
  const auto r = md::run_triaxial(s, o);
  const auto& first = r.rows.front();
  const auto& last = r.rows.back();
  const double m = sphere_mass(s.grains.r[0], s.material.density);
  const double T = std::sqrt(m / (2 * s.grains.r[0] * r.pressure));
  const double measured = (last.eps_a - first.eps_a) / (last.time - first.time) * T;
  EXPECT_NEAR(measured / 3e-4, 1.0, 1e-3);
  for (std::size_t k = 1; k < r.rows.size(); ++k) EXPECT_NEAR(r.rows[k].inertia / 3e-4, 1.0, 1e-2);
}

// A reversal flips the sign of d eps_a; the unloading branch ends when q is back to zero, and its
// initial slope is steeper than the loading curve's secant (unloading is elastic).
TEST(Triaxial, ReversalFlipsTheStrainDirection) {
  State s = shipped_a();
  auto o = short_test(1e-3);
  o.reverse_at = {3e-4};
  const auto r = md::run_triaxial(s, o);
  EXPECT_EQ(r.end, md::TriaxialEnd::QBackToZero);
  int sign_errors = 0, unloading_rows = 0;
  for (std::size_t k = 1; k < r.rows.size(); ++k) {
    const double de = r.rows[k].eps_a - r.rows[k - 1].eps_a;
    if (r.rows[k - 1].branch == 0) sign_errors += de < 0;
    if (r.rows[k - 1].branch == 1) sign_errors += de > 0, ++unloading_rows;
  }
  EXPECT_EQ(sign_errors, 0);
  EXPECT_GT(unloading_rows, 20);
  EXPECT_LE(r.rows.back().q_over_p, 0.02);
  EXPECT_GT(r.rows.back().eps_a, 0);  // plastic strain is left at q = 0
  const auto j = r.summary();
  ASSERT_EQ(j["reversals"].size(), 1u);
  EXPECT_NEAR(j["reversals"][0]["eps_a"].get<double>(), 3e-4, 2e-6);
  const double e_unload = j["reversals"][0]["tangent_modulus"].get<double>();
  double q_rev = 0;
  for (const auto& row : r.rows)
    if (row.branch == 0) q_rev = row.q_over_p;
  const double e_initial = j["initial_tangent_modulus"].get<double>();
  EXPECT_GT(e_unload, 1.3 * q_rev * r.pressure / 3e-4);  // stiffer than the loading secant
  // Unloading is elastic: its slope is E_m of the loaded network, stiffer than the initial one
  // (whose slope e_initial is) because its Hertz contacts carry more force along the axis, each
  // stiffness KN growing as FN^(1/3). So the ratio lies above 1 and below (sigma_1 / P)^(1/3) =
  // (1 + q/P)^(1/3), the gain of a contact whose force grew as the axial stress (1.25 here).
  // Measured 1.103 (A-1-100000, I = 1e-4, reversal at q/P = 0.962); on a C state the loaded
  // network's E_m is 1.12 times the initial one (docs/triaxial.md, "Load reversal on C").
  EXPECT_GT(e_unload / e_initial, 1.0);
  EXPECT_LT(e_unload / e_initial, std::cbrt(1 + q_rev));
}

// NCC: no contact is created: every final contact was an initial one (initial contacts may open
// and close again). The same test without NCC does create contacts, so the check can fail.
TEST(Triaxial, NccCreatesNoContact) {
  const State initial_state = shipped_a();
  std::set<std::pair<int, int>> initial;
  for (const auto& c : initial_state.contacts) initial.insert({c.i, c.j});
  const auto new_contacts = [&](bool ncc) {
    State s = initial_state;
    md::Settings settings;
    settings.ncc = ncc;
    md::run_triaxial(s, short_test(1e-3), settings);
    return std::count_if(s.contacts.begin(), s.contacts.end(),
                         [&](const Contact& c) { return !initial.count({c.i, c.j}); });
  };
  EXPECT_EQ(new_contacts(true), 0);
  EXPECT_GT(new_contacts(false), 10);
}

TEST(Triaxial, BadOptionsAreRefused) {
  State s = shipped_a();
  auto o = short_test(1e-3);
  o.reverse_at = {5e-4, 6e-4};  // the unloading branch must end below where it started
  EXPECT_THROW(md::run_triaxial(s, o), Error);
  o.reverse_at = {2e-3};        // beyond the end of the test
  EXPECT_THROW(md::run_triaxial(s, o), Error);
  o.reverse_at = {};
  o.inertia = -1;
  EXPECT_THROW(md::run_triaxial(s, o), Error);
}

// A fixed network that comes apart (NCC past the peak of the 500-grain C state at 10 kPa: the
// lateral stresses can no longer be held) stops the test as "sample_lost", with the reason, and
// the summary's peak is the one reached while the sample was held. Without the check the run
// goes on to strain_max with the lateral stresses far off their target.
TEST(Triaxial, LostSampleStopsTheTestAndKeepsThePeakReachedBefore) {
  const State c = read_state(std::string(QG_DATA_DIR) + "/states/C-1-10000.state");
  md::Settings ncc;
  ncc.ncc = true;
  md::TriaxialSettings o = short_test(3e-3);
  State s = c;
  const md::TriaxialResult r = md::run_triaxial(s, o, ncc);
  ASSERT_EQ(r.end, md::TriaxialEnd::SampleLost);
  EXPECT_EQ(r.info.status, Status::Rejected);
  EXPECT_EQ(r.info.message, r.lost_reason);
  EXPECT_FALSE(r.lost_reason.empty());
  ASSERT_GT(r.held_rows, 10u);
  ASSERT_LT(r.held_rows, r.rows.size() + 1);
  const nlohmann::json j = r.summary();
  double held_peak = -1, worst_held = 0;
  for (std::size_t k = 0; k < r.held_rows; ++k) {
    held_peak = std::max(held_peak, r.rows[k].q_over_p);
    worst_held = std::max({worst_held, std::abs(r.rows[k].sigma2 - r.pressure), std::abs(r.rows[k].sigma3 - r.pressure)});
  }
  EXPECT_DOUBLE_EQ(j["peak_q_over_P"].get<double>(), held_peak);
  EXPECT_LE(worst_held, o.lost_stress_error * r.pressure);
  EXPECT_GT(held_peak, 0.2);  // the network's peak (0.25 at I = 1e-5) was reached before
  EXPECT_LT(r.rows.back().eps_a, o.strain_max);

  o.lost_stress_error = 1e9;  // check off: the same run goes on to strain_max, the control lost
  o.min_coordination = 0;
  State t = c;
  const md::TriaxialResult u = md::run_triaxial(t, o, ncc);
  EXPECT_EQ(u.end, md::TriaxialEnd::StrainMax);
  EXPECT_GT(u.summary()["max_lateral_stress_error_over_P"].get<double>(), 0.5);
}
