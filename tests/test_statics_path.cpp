// Static solver, milestone 3: incremental Coulomb-constrained equilibrium along triaxial paths.
// Closed forms on the FCC lattice (sliding families, failure load), strain control past the
// peak with contacts opening, reversibility below sliding, the initial slope against the
// moduli on a real packing, a mechanism, a non-equilibrium input.
#include "path_checks.hpp"
#include "quasigran/analysis/packing.hpp"
#include "quasigran/io/path_output.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/md/triaxial.hpp"
#include "quasigran/statics/incremental.hpp"
#include "quasigran/statics/lattices.hpp"
#include "quasigran/statics/moduli.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

using namespace qg;
using namespace qg::statics;
using qg::test::expect_verified;

namespace {

const double kA = 1e-3;
const double kMu = 0.3;

// FCC under sigma_1 > sigma_2 = sigma_3 = P. By symmetry the motion stays affine; the 4 contact
// families per grain with a component along axis 1 ((1,+-1,0), (1,0,+-1)) carry fn_A and a
// tangential ft_A, the 2 lateral ones ((0,1,+-1)) only fn_B:
//   sigma_11 = 2 sqrt2 (fn_A + ft_A) / s^2,  sigma_22 = sqrt2 (fn_A - ft_A + fn_B) / s^2.
// Once the A families slide (ft_A = mu fn_A) the forces are statically determined, and the lattice
// fails when fn_B reaches 0: q/P = 2 (1 + mu) / (1 - mu) - 1 = (1 + 3 mu) / (1 - mu) (rigid-grain
// limit; deformable grains change the geometry by O(h/a)).
double fcc_failure(double mu) { return (1 + 3 * mu) / (1 - mu); }

PathResult run_path(const State& s, PathSettings set) { return StaticPath(std::move(set)).run(s); }

}  // namespace

TEST(StaticsPath, FccFailsAtTheClosedFormLoadWithTwoThirdsOfContactsSliding) {
  for (double h : {1e-4 * kA, 1e-6 * kA}) {  // kappa ~ 1e4 and ~ 1e6 (very stiff grains)
    const State s = fcc(2, kA, h, kMu);
    PathSettings set;
    set.q_max = 3;
    set.dq = 0.25;
    set.strain_takeover = false;  // the stress-controlled end itself (the takeover: next test)
    const PathResult r = run_path(s, set);
    EXPECT_EQ(r.end, PathEnd::NoEquilibrium) << r.info.message;
    EXPECT_NEAR(r.q_end, fcc_failure(kMu), (h > 1e-6 * kA ? 3e-3 : 3e-4) * fcc_failure(kMu)) << "h/a " << h / kA;
    const IncrementRecord& last = r.records.back();
    EXPECT_EQ(last.n_sliding, 128);  // 4 of the 6 contacts per grain, 32 grains
    EXPECT_EQ(last.n_open, 0);
    EXPECT_LT(last.residual, 1e-8);
    // Statically determined forces once sliding: fn_A from sigma_11, fn_B from sigma_22.
    const State& f = r.final_state;
    double fa = 0, fb = 0;
    int na = 0, nb = 0;
    for (const auto& c : f.contacts) {
      const Vec3 n = f.cell.min_image(f.grains.x[c.j] - f.grains.x[c.i]).normalized();
      if (std::abs(n[0]) > 0.5) {
        fa += c.fn, ++na;
        EXPECT_NEAR(c.ft.norm(), kMu * c.fn, 1e-9 * c.fn);
      } else {
        fb += c.fn, ++nb;
      }
    }
    fa /= na;
    fb /= nb;
    const Mat3 sigma = contact_stress(f);
    // sigma_11 / sigma_22 from the family forces (geometry of the strained cell to O(h/a)).
    const double ratio = 2 * (1 + kMu) * fa / ((1 - kMu) * fa + fb);
    EXPECT_NEAR(sigma(0, 0) / sigma(1, 1), ratio, 2e-3 * ratio);
    EXPECT_LT(fb, 0.05 * fa);  // the lateral family is almost unloaded at failure
    // The failure is certified by Ipopt's rigid capacity of the network at the last state: the
    // closed form again, and the path stopped at it (not a solver failure).
    ASSERT_TRUE(r.capacity.checked);
    EXPECT_EQ(r.capacity.status, "success");
    EXPECT_NEAR(r.capacity.q_over_P, fcc_failure(kMu), 3e-3 * fcc_failure(kMu));
    EXPECT_TRUE(r.capacity.at_capacity) << r.capacity.verdict << " at " << r.q_end << ", bound "
                                        << r.capacity.upper_bound;
  }
}

// Where stress increments fail, axial-strain increments take over and find the plateau of the
// failed lattice: the path ends as a limit load at the closed form, the network's, not the solver's.
TEST(StaticsPath, StressControlEndsAtTheLimitLoadThroughStrainIncrements) {
  const State s = fcc(2, kA, 1e-4 * kA, kMu);
  PathSettings set;
  set.q_max = 3;
  set.dq = 0.25;
  const PathResult r = run_path(s, set);
  EXPECT_EQ(r.end, PathEnd::LimitLoad) << r.info.message;
  EXPECT_GT(r.takeover_q, 2.0);
  EXPECT_LT(r.takeover_q, fcc_failure(kMu));
  EXPECT_NEAR(r.q_peak, fcc_failure(kMu), 3e-3 * fcc_failure(kMu));
  EXPECT_LE(r.q_end, r.q_peak);
  for (const auto& x : r.records) EXPECT_LT(x.residual, 1e-8);
  // The lattice fails at its rigid capacity (closed form): the certificate says so.
  ASSERT_TRUE(r.capacity.checked);
  EXPECT_TRUE(r.capacity.at_capacity) << r.capacity.verdict << " (capacity " << r.capacity.q_over_P << ")";
  const nlohmann::json j = to_json(r, set);
  EXPECT_EQ(j["end"], "limit load");
  EXPECT_DOUBLE_EQ(j["q_over_P_peak"].get<double>(), r.q_peak);
  EXPECT_DOUBLE_EQ(j["strain_takeover_at"].get<double>(), r.takeover_q);
}

// The takeover comes after takeover_after_halvings halvings of a failing stress increment: the
// stress-controlled part of the FCC path ends within one such halved step of the lattice's
// closed-form failure, never halved deeper, and strain increments carry it to the limit load
// either way.
TEST(StaticsPath, StrainIncrementsTakeOverAfterTakeoverAfterHalvings) {
  const State s = fcc(2, kA, 1e-4 * kA, kMu);
  double last_takeover = 0;
  for (int h : {2, 5}) {
    PathSettings set;
    set.q_max = 3;
    set.dq = 0.25;
    set.takeover_after_halvings = h;
    const PathResult r = run_path(s, set);
    EXPECT_EQ(r.end, PathEnd::LimitLoad) << r.info.message;
    EXPECT_NEAR(r.q_peak, fcc_failure(kMu), 3e-3 * fcc_failure(kMu)) << h;
    ASSERT_GT(r.takeover_q, 0) << h;
    EXPECT_LT(r.takeover_q, fcc_failure(kMu));
    EXPECT_GT(r.takeover_q, fcc_failure(kMu) - set.dq / std::pow(2.0, h)) << h;
    for (const IncrementRecord& x : r.records) {
      if (x.q_over_P <= r.takeover_q + 1e-9) {
        EXPECT_LE(x.halvings, h) << "q/P " << x.q_over_P;
      }
    }
    EXPECT_GT(r.takeover_q, last_takeover);  // fewer halvings, an earlier takeover
    last_takeover = r.takeover_q;
  }
}

// A turning point on the FCC lattice, and the reloading past it: stress increments reach the turn
// (snapped onto it), unload on the grid of the load step to q = 0, and reload until they fail just
// below the lattice's capacity, where strain increments carry the path to its limit load (a
// turning point behind the path does not stop the takeover). The lattice's stress increments only
// fail at the peak: the takeover that reaches a turn and unloads by strain decrements is the
// next test's, on a packing.
// A state at its own limit load (here the FCC lattice where its stress increments stop, as a
// state written mid-path by MD can be): the very first stress increment fails, and axial-strain
// increments take over at once, sized by E_m, instead of the path ending "no equilibrium".
TEST(StaticsPath, AStateAtItsLimitTakesOverByStrainAtTheFirstIncrement) {
  PathSettings stress_only;
  stress_only.q_max = 3;
  stress_only.dq = 0.25;
  stress_only.strain_takeover = false;
  const PathResult first = run_path(fcc(2, kA, 1e-4 * kA, kMu), stress_only);
  ASSERT_EQ(first.end, PathEnd::NoEquilibrium) << first.info.message;
  PathSettings set;
  set.q_max = 3;
  set.dq = 0.25;
  const PathResult r = run_path(with_touching_contacts(first.final_state), set);
  EXPECT_EQ(r.end, PathEnd::LimitLoad) << r.info.message;
  EXPECT_NEAR(r.takeover_q, first.q_end, 1e-9);
  EXPECT_GE(r.q_peak, first.q_end - 1e-9);
  EXPECT_NEAR(r.q_peak, fcc_failure(kMu), 3e-3 * fcc_failure(kMu));
  for (const IncrementRecord& x : r.records) EXPECT_LT(x.residual, 1e-4);
}

TEST(StaticsPath, ReloadingPastATurningPointEndsAtTheLimitLoad) {
  const State s = fcc(2, kA, 1e-4 * kA, kMu);
  PathSettings set;
  set.q_max = 3;
  set.dq = 0.25;
  set.max_halvings = 0;
  const double turn = 2.6;
  set.unload_at = {turn};
  const PathResult r = run_path(s, set);
  EXPECT_EQ(r.end, PathEnd::LimitLoad) << r.info.message;
  EXPECT_NEAR(r.takeover_q, 2.5, 1e-9);  // on the reloading: 2.5 -> 2.75 (past 2.714) fails at once
  EXPECT_NEAR(r.q_peak, fcc_failure(kMu), 3e-3 * fcc_failure(kMu));
  ASSERT_EQ(r.turns.size(), 1u);
  const std::size_t top = r.turns[0].record;
  EXPECT_NEAR(r.records[top].q_over_P, turn, 1e-8);
  std::size_t bottom = 0;
  for (std::size_t k = top + 1; k < r.records.size() && !bottom; ++k) {
    EXPECT_LT(r.records[k].q_over_P, r.records[k - 1].q_over_P) << k;
    if (r.records[k].q_over_P <= 1e-8) bottom = k;
  }
  EXPECT_NEAR(r.records[top + 1].q_over_P, 2.5, 1e-8);
  EXPECT_EQ(bottom - top, 11u);  // 2.6 -> 2.5, 2.25, ..., 0
  EXPECT_GT(r.records.back().q_over_P, turn);
  for (const auto& x : r.records) EXPECT_LT(x.residual, 1e-8);
}

// A turning point above the load where stress increments fail (the shipped 250-grain packing:
// they fail at q/P ~0.063, strain increments go on to the peak ~0.084): strain increments
// carry the path to the turn, strain decrements unload it to q = 0 with the slope of E_m of the
// network at the turn (ModuliSolver, an independent computation: SPEC §7 check 4), and the
// reloading, stress-controlled, is taken over again and ends near the peak, above the turn.
TEST(StaticsPath, StrainIncrementsCarryThePathToATurningPointAndUnloadIt) {
  const State s = read_state(std::string(QG_DATA_DIR) + "/packings/mu03-250.state");
  PathSettings set;
  set.dq = 0.025;
  set.q_max = 0.2;
  const double turn = 0.075;
  set.unload_at = {turn};
  const PathResult r = run_path(s, set);
  // Near this network's peak the path is sensitive to round-off (the thread count of the linear
  // algebra): it ends at the limit load or a failed strain increment there, above the turn.
  EXPECT_TRUE(r.end == PathEnd::LimitLoad || r.end == PathEnd::NoEquilibrium) << r.info.message;
  ASSERT_GT(r.takeover_q, 0.0);
  EXPECT_LT(r.takeover_q, turn);  // the turn is reached by strain increments
  ASSERT_EQ(r.turns.size(), 1u);
  const std::size_t top = r.turns[0].record;
  EXPECT_GE(r.records[top].q_over_P, turn);
  EXPECT_LT(r.records[top].q_over_P, turn + 1e-3);  // approached, not overshot
  std::size_t bottom = 0;
  for (std::size_t k = top + 1; k < r.records.size() && !bottom; ++k) {
    EXPECT_LT(r.records[k].q_over_P, r.records[k - 1].q_over_P) << k;
    if (r.records[k].q_over_P <= 1e-3 * set.dq) bottom = k;
  }
  ASSERT_GT(bottom, top + 1);
  EXPECT_GT(r.records[bottom].q_over_P, -0.1 * set.dq);  // the last decrement lands at q = 0
  // The first unloading decrement (a third of the load) starts with E_m of the loaded network:
  // measured 0.971 E_m (the secant falls as the unloading proceeds: 0.951 after 0.048 P).
  const IncrementRecord &at = r.records[top], &next = r.records[top + 1];
  const double slope = (at.sigma[0] - next.sigma[0]) / (at.eps_a - next.eps_a);
  ASSERT_TRUE(std::isfinite(r.turns[0].E_m));
  EXPECT_NEAR(slope / r.turns[0].E_m, 1.0, 0.05);
  EXPECT_GT(r.q_peak, turn);
  for (const auto& x : r.records) EXPECT_LT(x.residual, set.verify_tol);
}

// Strain control passes the peak: q stays on the plateau of the failed lattice while the lateral
// family opens (an increment that opens contacts), every contact sliding or open, and the
// sample dilates.
TEST(StaticsPath, StrainControlPassesThePeakAndOpensContacts) {
  const State s = fcc(2, kA, 1e-4 * kA, kMu);
  PathSettings set;
  set.control = PathControl::Strain;
  set.deps = 4e-5;
  set.q_max = 10;  // never reached
  set.max_increments = 12;
  const PathResult r = run_path(s, set);
  EXPECT_EQ(r.end, PathEnd::MaxIncrements) << r.info.message;
  ASSERT_EQ(r.records.size(), 13u);
  const IncrementRecord& last = r.records.back();
  EXPECT_EQ(last.n_open, 64);
  EXPECT_EQ(last.n_sliding, 128);
  EXPECT_NEAR(last.q_over_P, fcc_failure(kMu), 3e-3 * fcc_failure(kMu));
  double eps_v_max = 0;
  for (const auto& x : r.records) {
    eps_v_max = std::max(eps_v_max, x.eps_v);
    EXPECT_LT(x.residual, 1e-8);
    EXPECT_GE(x.min_slip_work, 0.0);
  }
  EXPECT_LT(last.eps_v, eps_v_max - 1e-5);  // dilation after the peak
}

// Load to q = 0.5 P, unload to 0, reload to 0.6 P. Frictionless, the response is elastic and
// retraces exactly. With friction and no sliding it does not quite: the law rescales FT by
// KT(h)/KT(h_old) when KT falls (SPEC §2), so the tangential forces built on loading are not all
// recovered on unloading: a small residual strain, as the law implies.
TEST(StaticsPath, UnloadingRetracesWithoutFrictionOnly) {
  for (double mu : {0.0, kMu}) {
    const State s = fcc(2, kA, 1e-4 * kA, mu);
    PathSettings set;
    set.dq = 0.1;
    set.unload_at = {0.5};
    set.q_max = 0.6;
    const PathResult r = run_path(s, set);
    EXPECT_EQ(r.end, PathEnd::ReachedQmax) << r.info.message;
    // 0 -> 0.5 (5 increments) -> 0 (5) -> 0.6 (6).
    ASSERT_EQ(r.records.size(), 17u);
    EXPECT_NEAR(r.records[10].q_over_P, 0, 1e-8);  // Newton tolerance 1e-9 on each stress
    for (const auto& x : r.records) EXPECT_EQ(x.n_sliding, 0);
    const double top = r.records[5].eps_a;
    // The turning point and E_m of the network there: the first unloading increment (0.1 P, a
    // fifth of the load) has that slope within 1% without friction (Hertz curvature); with it,
    // 2.5% stiffer (measured: the law's FT, rescaled as KT falls, makes unloading stiffer than
    // the tangent of the loaded state over a step that large).
    ASSERT_EQ(r.turns.size(), 1u);
    EXPECT_EQ(r.turns[0].record, 5u);
    EXPECT_NEAR(r.turns[0].q_over_P, 0.5, 1e-8);
    ASSERT_TRUE(std::isfinite(r.turns[0].E_m));
    const IncrementRecord &at = r.records[5], &next = r.records[6];
    const double unloading_slope = (at.sigma[0] - next.sigma[0]) / (at.eps_a - next.eps_a);
    EXPECT_NEAR(unloading_slope / r.turns[0].E_m, mu == 0 ? 1.0 : 1.025, mu == 0 ? 0.01 : 0.005);
    EXPECT_EQ(to_json(r, set)["turning_points"][0]["E_m"].get<double>(), r.turns[0].E_m);
    if (mu == 0) {
      EXPECT_NEAR(r.records[10].eps_a, 0, 1e-8 * top);
      EXPECT_NEAR(r.records[3].eps_a, r.records[7].eps_a, 1e-8 * top);  // q = 0.3 up and down
    } else {
      EXPECT_GT(r.records[10].eps_a, 1e-4 * top);
      EXPECT_LT(r.records[10].eps_a, 0.05 * top);
    }
  }
}

// A small grain in an octahedral hole of the FCC lattice, 1e-5 R short of touching: a rattler,
// outside the network. Axial compression brings its two neighbours along axis 1 onto it: the
// path reports them as new contacts (which the fixed network, like MD NCC, ignores) from the
// increment where the gap closes, eps_a ~ gap / (distance to the neighbours).
TEST(StaticsPath, OverlapsOutsideTheNetworkAreReportedAsNewContacts) {
  State s = fcc(2, kA, 1e-4 * kA, kMu);
  const Vec3 site = s.grains.x[0] + Vec3(0.5 * s.cell.L[0] / 2, 0, 0);  // half a cube edge along axis 1
  double nearest = 1e300;
  for (const Vec3& x : s.grains.x) nearest = std::min(nearest, s.cell.min_image(x - site).norm());
  const double R = kA / 2, gap = 1e-5 * R;
  s.grains.add(s.cell.wrap(site), nearest - R - gap);
  PathSettings set;
  set.dq = 0.1;
  set.q_max = 0.5;
  const PathResult r = run_path(s, set);
  EXPECT_EQ(r.end, PathEnd::ReachedQmax) << r.info.message;
  EXPECT_EQ(r.records.front().n_new_contacts, 0);
  const IncrementRecord& last = r.records.back();
  ASSERT_GT(last.eps_a * nearest, 2 * gap);  // the gap has closed by the end
  EXPECT_EQ(last.n_new_contacts, 2);
  EXPECT_GT(last.max_new_overlap, 0.0);
  EXPECT_LT(last.max_new_overlap, last.eps_a * nearest / (nearest - R - gap));
  // The first reported increment is the first whose axial strain closes the gap (within the
  // lateral and non-affine parts of the motion: the neighbours move with the lattice, affinely).
  EXPECT_GT(r.new_contacts_q, 0.0);
  for (const auto& x : r.records) {
    if (x.eps_a * nearest < 0.5 * gap) {
      EXPECT_EQ(x.n_new_contacts, 0) << x.q_over_P;
    }
    if (x.eps_a * nearest > 1.5 * gap) {
      EXPECT_EQ(x.n_new_contacts, 2) << x.q_over_P;
    }
  }
  EXPECT_EQ(to_json(r, set)["new_contacts_from"].get<double>(), r.new_contacts_q);
}

// On a real packing: the initial slope dq/deps_a equals E_m of `moduli` (same network, all
// contacts sticking at the start), and every increment passes the independent checks.
TEST(StaticsPath, InitialSlopeOfAPackingEqualsItsYoungModulus) {
  const State s = read_state(std::string(QG_DATA_DIR) + "/states/A-1-100000.state");
  ModuliSettings ms;
  ms.strains = StrainDofs::Diagonal;
  ModuliSolver mod(ms);
  mod.compute(s);
  ASSERT_TRUE(mod.info().ok()) << mod.info().message;
  PathSettings set;
  set.q_max = 0.01;
  set.dq = 0.005;
  const PathResult r = run_path(s, set);
  ASSERT_EQ(r.end, PathEnd::ReachedQmax) << r.info.message;
  ASSERT_EQ(r.records.size(), 3u);
  const double P = r.pressure;
  const double slope = (r.records[1].q_over_P - r.records[0].q_over_P) * P / r.records[1].eps_a;
  EXPECT_NEAR(slope, mod.result().exact.E_m, 0.01 * mod.result().exact.E_m);
  for (std::size_t k = 1; k < r.records.size(); ++k) {
    EXPECT_LT(r.records[k].residual, 1e-8);
    EXPECT_LE(r.records[k].coulomb_excess, 1e-9);
  }
  std::printf("E_m (moduli) %.5g MPa, initial static slope %.5g MPa, %.2f s for 2 increments\n",
              mod.result().exact.E_m / 1e6, slope / 1e6, r.seconds);
}

// The library prints nothing: the progress of a path reaches the caller through
// PathSettings::on_progress (every progress_seconds), here after every increment.
TEST(StaticsPath, ProgressIsReportedThroughTheCallbackOnly) {
  const State s = read_state(std::string(QG_DATA_DIR) + "/states/A-1-100000.state");
  PathSettings set;
  set.q_max = 0.01;
  set.dq = 0.005;
  set.progress_seconds = 1e-12;
  std::vector<PathProgress> reports;
  set.on_progress = [&](const PathProgress& p) { reports.push_back(p); };
  testing::internal::CaptureStderr();
  const PathResult r = run_path(s, set);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  ASSERT_EQ(r.end, PathEnd::ReachedQmax) << r.info.message;
  ASSERT_EQ(reports.size(), r.records.size() - 1);
  for (std::size_t k = 0; k < reports.size(); ++k) {
    const PathProgress& p = reports[k];
    const IncrementRecord& x = r.records[k + 1];
    EXPECT_EQ(p.increment, k + 1);
    EXPECT_EQ(p.q_over_P, x.q_over_P);
    EXPECT_EQ(p.eps_a, x.eps_a);
    EXPECT_EQ(p.eps_v, x.eps_v);
    EXPECT_EQ(p.n_sliding, x.n_sliding);
    EXPECT_EQ(p.n_open, x.n_open);
    EXPECT_GT(p.seconds, 0);
    EXPECT_GE(p.seconds_left, 0);  // stress control to q-max: an estimate
  }
}

// Chains along axis 1: no lateral contact, no lateral stiffness: the tangent is singular and the
// path stops at once, saying so, instead of returning a made-up state.
TEST(StaticsPath, MechanismStopsThePathWithAReason) {
  const State s = orthorhombic_lattice(3, Vec3(kA - 1e-4 * kA, 1.3 * kA, 1.3 * kA), kA, kMu);
  PathSettings set;
  set.q_max = 0.5;
  set.dq = 0.1;
  set.max_halvings = 3;
  const PathResult r = run_path(s, set);
  EXPECT_TRUE(r.end == PathEnd::Singular || r.end == PathEnd::NoEquilibrium) << to_string(r.end);
  EXPECT_EQ(r.records.size(), 1u);
  EXPECT_FALSE(r.info.message.empty());
}

TEST(StaticsPath, NonEquilibriumInputIsRefusedWithTheResidual) {
  State s = read_state(std::string(QG_DATA_DIR) + "/states/A-1-10000.state");
  s.contacts[0].fn *= 3;
  try {
    run_path(s, {});
    FAIL() << "accepted a state out of equilibrium";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not in equilibrium: max net force"), std::string::npos) << e.what();
  }
}

// The snap-through set-up: the 500-grain C state at 10 kPa, strain increments of 2e-5 halved at
// most twice, where the path without crossing stops ("no equilibrium").
struct SnapCase {
  State s = read_state(std::string(QG_DATA_DIR) + "/states/C-1-10000.state");
  PathSettings set;
  PathResult off;
  SnapCase() {
    set.control = PathControl::Strain;
    set.deps = 2e-5;
    set.q_max = 10;
    set.max_increments = 8;
    set.max_halvings = 2;
    set.relax_after_halvings = 2;
    set.certify_failure = false;
    set.progress_seconds = 0;
    set.relax_steps = 0;
    off = run_path(s, set);
    set.relax_steps = 400000;
  }
  // With crossing on: past where the path without it stopped, every accepted increment passes
  // the independent check at the Newton solver's acceptance (its stall tolerance), with eps_a rising.
  void expect_crossed(const PathResult& on) const {
    EXPECT_EQ(on.end, PathEnd::MaxIncrements) << on.info.message;
    EXPECT_GT(on.relaxations + on.renetworks, 0);
    EXPECT_GT(on.records.size(), off.records.size());
    EXPECT_GT(on.records.back().q_over_P, off.q_end);
    expect_verified(on, PathSettings{}.stall_tolerance, 1);
    for (std::size_t k = 1; k < on.records.size(); ++k)
      EXPECT_GT(on.records[k].eps_a, on.records[k - 1].eps_a) << "increment " << k;
  }
};

// Grains that carry nothing leave the network and snaps are crossed by MD relaxation at fixed
// strain.
TEST(StaticsPath, SnapThroughsAreCrossedByRelaxationAndEveryIncrementVerified) {
  const SnapCase c;
  ASSERT_EQ(c.off.end, PathEnd::NoEquilibrium) << c.off.info.message;
  c.expect_crossed(run_path(c.s, c.set));
}

// The same crossings by Ipopt's energy minimizer (energy_step.hpp), MD taking those it fails.
TEST(StaticsPath, SnapThroughsAreCrossedByTheEnergyMinimizerAndEveryIncrementVerified) {
  SnapCase c;
  ASSERT_EQ(c.off.end, PathEnd::NoEquilibrium) << c.off.info.message;
  c.set.crossing = SnapCrossing::EnergyMinimization;
  const PathResult on = run_path(c.s, c.set);
  EXPECT_GT(on.energy_crossings, 0);
  EXPECT_EQ(on.relax_md_steps > 0, on.relaxations > 0);
  c.expect_crossed(on);
}

// A stop request raised while the path runs (here by another thread, as the CLI's signal
// handler does) is polled inside the increments too (Newton, continuation, the MD of a
// crossing): the path ends "stopped", and its final state is exactly the last accepted
// increment's, not a crossing's half-relaxed state (the same path run to that increment count
// ends on the same state, bit for bit).
TEST(StaticsPath, StopRequestEndsThePathAtTheLastAcceptedIncrement) {
  SnapCase c;
  c.set.max_increments = 1000;
  std::atomic<bool> stop{false};
  c.set.stop_requested = &stop;
  std::thread raiser([&stop] {
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    stop = true;
  });
  const PathResult stopped = run_path(c.s, c.set);
  raiser.join();
  ASSERT_EQ(stopped.end, PathEnd::Stopped) << stopped.info.message;
  EXPECT_EQ(stopped.info.message, "stop requested");
  for (std::size_t k = 1; k < stopped.records.size(); ++k)
    EXPECT_LT(stopped.records[k].residual, c.set.stall_tolerance);
  c.set.stop_requested = nullptr;
  c.set.max_increments = static_cast<int>(stopped.records.size()) - 1;
  const PathResult same = run_path(c.s, c.set);
  ASSERT_EQ(same.records.size(), stopped.records.size()) << same.info.message;
  ASSERT_EQ(same.final_state.grains.size(), stopped.final_state.grains.size());
  for (std::size_t g = 0; g < same.final_state.grains.size(); ++g)
    ASSERT_EQ(same.final_state.grains.x[g], stopped.final_state.grains.x[g]) << "grain " << g;
  EXPECT_EQ(same.final_state.cell.L, stopped.final_state.cell.L);
  std::printf("stopped after %zu accepted increments, %d relaxations\n", stopped.records.size() - 1,
              stopped.relaxations);
}

// Where a crossing's MD ran out of steps, what MD left decides the end: lateral stresses lost once
// a load was carried, from the peak or past it, is the network lost (its limit load the peak:
// StaticsPath.ANetworkLostFromItsPeakEndsAtThatLimitLoad); at rest within the SPEC's 1e-4 but not
// within the crossing's tighter tolerance, after a peak, the network creeps (a limit load: the
// bidisperse C state of docs/static-solver.md ended so, max force 9.6e-5); anything else is no
// equilibrium.
TEST(StaticsPath, FailedCrossingEndsByWhatMdLeft) {
  const double tol = 1e-4;
  EXPECT_EQ(failed_crossing_end(0, 0, 0.5, 0.066, tol), PathEnd::NetworkLost);
  EXPECT_EQ(failed_crossing_end(0, 0, 0.49, 0.066, tol), PathEnd::NoEquilibrium);
  EXPECT_EQ(failed_crossing_end(0, 0, 1.0, 0.066, tol), PathEnd::NetworkLost);  // lost from the peak itself
  EXPECT_EQ(failed_crossing_end(0, 0, 1.0, 0.0, tol), PathEnd::NoEquilibrium);  // no load carried yet
  EXPECT_EQ(failed_crossing_end(9.6e-5, 3e-5, 2e-5, 0.2289, tol), PathEnd::LimitLoad);
  EXPECT_EQ(failed_crossing_end(1.2e-4, 3e-5, 2e-5, 0.2289, tol), PathEnd::NoEquilibrium);
  EXPECT_EQ(failed_crossing_end(9.6e-5, 1.2e-4, 2e-5, 0.2289, tol), PathEnd::NoEquilibrium);
  EXPECT_EQ(failed_crossing_end(9.6e-5, 3e-5, 1.2e-4, 0.2289, tol), PathEnd::NoEquilibrium);
  EXPECT_EQ(failed_crossing_end(5e-5, 5e-5, 5e-5, 0, tol), PathEnd::NoEquilibrium);  // no peak yet
  EXPECT_EQ(failed_crossing_end(5e-5, 5e-5, 5e-5, 0.1, 1e-5), PathEnd::NoEquilibrium);  // a tighter check
}

// The continuation's merit counts a stress error as if spread over every grain: an axial stress
// error x weighs as much as a force error x on every grain, and a residual repeated on a packing's
// periodic replicas (each grain's rows copied, the stresses the same) has the merit of the
// original. The maximum, Newton's test, is unchanged by either.
TEST(StaticsPath, TheMeritWeighsAStressErrorAsIfSpreadOverEveryGrain) {
  const double a = 1e-3, P = 1e5, V = 2e-6;
  DofLayout d;
  d.active = 500;
  d.rotations = true;
  d.strains = 3;
  Eigen::VectorXd stress = Eigen::VectorXd::Zero(d.size()), grains = stress;
  stress[d.strain(0)] = 0.1 * V * P;
  for (int k = 0; k < d.active; ++k) grains[d.translation(k) + 1] = 0.1 * a * a * P;
  const ScaledResidual s = scaled_residual(stress, d, a, P, V), g = scaled_residual(grains, d, a, P, V);
  EXPECT_NEAR(s.max, 0.1, 1e-12);
  EXPECT_NEAR(g.max, 0.1, 1e-12);
  EXPECT_NEAR(s.merit, g.merit, 1e-12 * g.merit);

  // Eight replicas: the grain rows of each copied (a torque error among them), the stress errors
  // the same (rows V sigma, in a volume 8 V).
  Eigen::VectorXd one = grains;
  one[d.rotation(7) + 2] = 0.3 * a * a * a * P;
  one[d.strain(1)] = -0.02 * V * P;
  DofLayout d8 = d;
  d8.active = 8 * d.active;
  Eigen::VectorXd eight = Eigen::VectorXd::Zero(d8.size());
  for (int c = 0; c < 8; ++c)
    for (int k = 0; k < d.active; ++k) {
      eight.segment<3>(d8.translation(c * d.active + k)) = one.segment<3>(d.translation(k));
      eight.segment<3>(d8.rotation(c * d.active + k)) = one.segment<3>(d.rotation(k));
    }
  for (int k = 0; k < 3; ++k) eight[d8.strain(k)] = 8 * one[d.strain(k)];  // V sigma: 8 V
  const ScaledResidual r1 = scaled_residual(one, d, a, P, V), r8 = scaled_residual(eight, d8, a, P, 8 * V);
  EXPECT_NEAR(r8.merit, r1.merit, 1e-12 * r1.merit);
  EXPECT_NEAR(r8.max, r1.max, 1e-12 * r1.max);
  EXPECT_NEAR(r1.max, 0.3, 1e-12);
}

// MD NCC's triaxial test of `s` at I = 1e-5 to `strain_max` (rows every `record_strain`; 0: the
// default).
md::TriaxialResult md_ncc(State s, double strain_max, double record_strain = 0) {
  md::TriaxialSettings o;
  o.inertia = 1e-5;
  o.strain_max = strain_max;
  o.record_strain = record_strain;
  o.progress_seconds = 0;
  md::Settings ms;
  ms.ncc = true;
  return md::run_triaxial(s, o, ms);
}

// The largest |q/P| difference between a static path and MD NCC at the static path's strains
// (MD's rows interpolated linearly in eps_a).
double largest_gap_to_md(const PathResult& p, const std::vector<md::TriaxialRow>& md) {
  double worst = 0;
  for (const IncrementRecord& x : p.records) {
    std::size_t k = 1;
    while (k + 1 < md.size() && md[k].eps_a < x.eps_a) ++k;
    const double w = (x.eps_a - md[k - 1].eps_a) / (md[k].eps_a - md[k - 1].eps_a);
    worst = std::max(worst, std::abs(x.q_over_P - (md[k - 1].q_over_p + w * (md[k].q_over_p - md[k - 1].q_over_p))));
  }
  return worst;
}

// A crossing's strain goes through the strain rate (PathSettings::relax_inertia), as MD NCC
// applies it, so the relaxed path stays near MD NCC's: applied at once, affinely, it loads the
// contacts over one jump, they slip, the grains then move back non-affinely, and the path lands
// lower at every crossing (on this case every increment is a crossing).
TEST(StaticsPath, CrossedSnapsStayOnTheMdNccPath) {
  SnapCase c;
  const md::TriaxialResult md = md_ncc(c.s, 0.9e-4, 1e-6);
  ASSERT_EQ(md.end, md::TriaxialEnd::StrainMax) << md.info.message;
  c.set.max_increments = 16;
  const PathResult gradual = run_path(c.s, c.set);
  c.set.relax_inertia = 0;
  const PathResult at_once = run_path(c.s, c.set);
  ASSERT_GE(gradual.relaxations, 8);
  ASSERT_GE(at_once.relaxations, 8);
  ASSERT_GT(gradual.records.back().eps_a, 7e-5);
  const double g = largest_gap_to_md(gradual, md.rows), a = largest_gap_to_md(at_once, md.rows);
  std::printf("largest q/P gap to MD NCC (I = 1e-5): strain through the rate %.4g, at once %.4g\n", g, a);
  EXPECT_LT(g, 5e-3);
  EXPECT_GT(a, 2 * g);
}

// A shipped state (data/states/...) loaded to its limit: MD NCC at I = 1e-5 and the static path
// (dq 0.1, to q/P 3) on the same network, every increment of the path verified.
struct LimitAgainstMd {
  md::TriaxialEnd md_end;
  double md_peak;
  PathResult path;
};
LimitAgainstMd limit_against_md_ncc(const std::string& state) {
  const State s = read_state(std::string(QG_DATA_DIR) + "/states/" + state);
  const md::TriaxialResult md = md_ncc(s, 2e-3);
  PathSettings set;
  set.q_max = 3;
  set.dq = 0.1;
  set.progress_seconds = 0;
  set.certify_failure = false;
  LimitAgainstMd out{md.end, md.summary()["peak_q_over_P"].get<double>(), run_path(s, set)};
  std::printf("%s: static %s at q/P peak %.4f (MD NCC at I = 1e-5: %.4f, %s)\n", state.c_str(),
              to_string(out.path.end), out.path.q_peak, out.md_peak, md::to_string(out.md_end));
  for (std::size_t k = 1; k < out.path.records.size(); ++k)
    EXPECT_LT(out.path.records[k].residual, 1e-4) << "increment " << k;
  return out;
}

// The loose polydisperse state of issue 14 (a gas compressed with friction: z* 4.72, 14% rattlers,
// data/states/README.md): its fixed network fails by snaps and comes apart. The static path ends
// at its limit load (or where the network comes apart past it), at MD NCC's peak on the same
// network within 0.01, every increment verified.
TEST(StaticsPath, LoosePolydisperseStateEndsAtMdNccsPeak) {
  const LimitAgainstMd c = limit_against_md_ncc("poly/D-uniform-2-100000.state");
  const PathResult& r = c.path;
  const double md_peak = c.md_peak;
  EXPECT_TRUE(limit_end(r.end)) << r.info.message;
  EXPECT_GT(r.relaxations, 0);
  EXPECT_NEAR(r.q_peak, md_peak, 0.01);
}

// A network that comes apart in one snap from the top of its path (a polydisperse protocol C
// state, not among those the crossing was tuned on): the MD crossing finds the lateral stresses
// lost, as MD NCC's sample_lost, and the path ends as a network lost at that peak, not as "no
// equilibrium". MD NCC on the same state loses the sample too, near the same load.
TEST(StaticsPath, ANetworkLostFromItsPeakEndsAtThatLimitLoad) {
  const LimitAgainstMd c = limit_against_md_ncc("poly/C-uniform-4-100000.state");
  EXPECT_EQ(c.md_end, md::TriaxialEnd::SampleLost);
  EXPECT_EQ(c.path.end, PathEnd::NetworkLost) << c.path.info.message;
  EXPECT_EQ(to_status(c.path.end), Status::Success);
  EXPECT_NEAR(c.path.q_peak, c.md_peak, 0.02);
}

// The contact law in sub-steps over each increment (PathSettings::law_substeps) integrates the
// tangential force as MD does, step by step, where one step takes KT at the end of the increment:
// the path's error against a fine path falls (measured on this state, q/P 0.8: dq 0.2 3.5e-3 with
// one step, 9.5e-4 with four; docs/static-solver.md, "Sub-stepping the law"), and every
// increment is verified as before.
TEST(StaticsPath, SubSteppingTheLawOverAnIncrementReducesItsError) {
  const State s = read_state(std::string(QG_DATA_DIR) + "/states/A-1-100000.state");
  PathSettings set;
  set.q_max = 0.4;
  set.dq = 0.025;
  const PathResult fine = run_path(s, set);
  set.dq = 0.2;
  const PathResult one = run_path(s, set);
  set.law_substeps = 4;
  const PathResult four = run_path(s, set);
  for (const PathResult* r : {&fine, &one, &four}) {
    ASSERT_EQ(r->end, PathEnd::ReachedQmax) << r->info.message;
    expect_verified(*r, set.verify_tol);
  }
  const double ref = fine.records.back().eps_a;
  const double e1 = std::abs(one.records.back().eps_a - ref) / ref;
  const double e4 = std::abs(four.records.back().eps_a - ref) / ref;
  std::printf("eps_a error at q/P 0.4, dq 0.2: one step %.3e, four %.3e\n", e1, e4);
  EXPECT_GT(e1, 1e-3);
  EXPECT_LT(e4, 0.5 * e1);
}

// Linear tails at a Coulomb kink (a contact at |ft| = mu fn flipping between sticking and sliding,
// so that Newton and the continuation gain less than half a digit per iteration) are accepted
// below PathSettings::stall_tolerance, by the continuation as by Newton. On the bidisperse A
// state at the former tolerance (1e-6) such tails end in halvings and cost more iterations; the
// equilibria accepted either way are the same path, each verified independently.
TEST(StaticsPath, TailsStalledAtAKinkAreAcceptedBelowTheStallTolerance) {
  const State s = read_state(std::string(QG_DATA_DIR) + "/states/poly/A-bidisperse-1-100000.state");
  PathSettings set;
  set.q_max = 0.8;
  set.dq = 0.1;
  const PathResult loose = run_path(s, set);
  set.stall_tolerance = 1e-6;  // the former default
  const PathResult exact = run_path(s, set);
  double loosest = 0;
  for (const PathResult* r : {&loose, &exact}) {
    ASSERT_EQ(r->end, PathEnd::ReachedQmax) << r->info.message;
    expect_verified(*r, PathSettings{}.stall_tolerance, 1);
  }
  for (std::size_t k = 1; k < loose.records.size(); ++k) loosest = std::max(loosest, loose.records[k].residual);
  std::printf("stall tolerance %.0e: %d Newton + %d continuation iterations, %zu increments; 1e-6: %d + %d, %zu\n",
              PathSettings{}.stall_tolerance, loose.newton_iterations, loose.continuation_iterations,
              loose.records.size(), exact.newton_iterations, exact.continuation_iterations,
              exact.records.size());
  // The rule acted: some increment was accepted on a tail between the two tolerances.
  EXPECT_GT(loosest, 1e-6);
  // Measured (2026-12-25): 99 + 31 against 119 + 75 iterations with one OpenMP thread (as ctest
  // runs it), 107 + 29 against 241 + 80 with two; the accepted increments' summation order
  // follows the thread count.
  EXPECT_LT(loose.continuation_iterations + loose.newton_iterations,
            0.85 * (exact.continuation_iterations + exact.newton_iterations));
  EXPECT_LT(loose.records.size(), exact.records.size());
  const double e = exact.records.back().eps_a;
  EXPECT_NEAR(loose.records.back().eps_a, e, 1e-3 * e);
}

// The continuation gives up at PathSettings::continuation_max_damping (300): a step rejected
// there only gets shorter along the same direction at more damping, so the former limit (1e4)
// spent iterations that were never accepted. On the 250-grain packing past its takeover to the
// limit load the two limits accept the same increments (measured: 485 against 528 continuation
// iterations).
TEST(StaticsPath, TheContinuationsDampingLimitChangesNoAcceptedIncrement) {
  const State s = read_state(std::string(QG_DATA_DIR) + "/packings/mu03-250.state");
  PathSettings set;
  set.q_max = 0.2;
  set.dq = 0.025;
  const PathResult now = run_path(s, set);
  set.continuation_max_damping = 1e4;  // the former limit
  const PathResult before = run_path(s, set);
  ASSERT_EQ(now.end, before.end) << now.info.message << " / " << before.info.message;
  ASSERT_EQ(now.records.size(), before.records.size());
  for (std::size_t k = 0; k < now.records.size(); ++k) {
    EXPECT_NEAR(now.records[k].eps_a, before.records[k].eps_a, 1e-12 * std::abs(before.records[k].eps_a)) << k;
    EXPECT_NEAR(now.records[k].q_over_P, before.records[k].q_over_P, 1e-12) << k;
  }
  expect_verified(now, set.verify_tol);
  std::printf("continuation iterations: limit 300 %d, 1e4 %d\n", now.continuation_iterations,
              before.continuation_iterations);
  EXPECT_LT(now.continuation_iterations, before.continuation_iterations);
}

// A failure is "below the rigid capacity" only under the certified lower bound, "at" it only near
// the upper bound; in between (a wide gap, or no dual bound) neither is claimed.
TEST(StaticsPath, FailureVerdictClaimsOnlyWhatTheBoundsProve) {
  FailureCertificate f;
  f.q_over_P = 0.35;
  f.upper_bound = 0.48;
  judge_failure(f, 0.4795, true);
  EXPECT_TRUE(f.at_capacity) << f.verdict;
  judge_failure(f, 0.40, true);
  EXPECT_FALSE(f.at_capacity);
  EXPECT_NE(f.verdict.find("not decided"), std::string::npos) << f.verdict;
  judge_failure(f, 0.3495, true);  // within 1e-3 under the lower bound: not below it
  EXPECT_NE(f.verdict.find("not decided"), std::string::npos) << f.verdict;
  judge_failure(f, 0.3485, true);
  EXPECT_EQ(f.verdict.rfind("below the rigid capacity", 0), 0u) << f.verdict;
  judge_failure(f, 0.30, true);
  EXPECT_FALSE(f.at_capacity);
  EXPECT_EQ(f.verdict.rfind("below the rigid capacity", 0), 0u) << f.verdict;
  EXPECT_NE(f.verdict.find("limit load"), std::string::npos) << f.verdict;
  judge_failure(f, 0.30, false);
  EXPECT_NE(f.verdict.find("failed first"), std::string::npos) << f.verdict;
  judge_failure(f, std::nan(""), false);  // no number proves anything
  EXPECT_FALSE(f.at_capacity);
  EXPECT_NE(f.verdict.find("not decided"), std::string::npos) << f.verdict;
  f.upper_bound = INFINITY;
  judge_failure(f, 0.36, false);
  EXPECT_FALSE(f.at_capacity);
  EXPECT_NE(f.verdict.find("no upper bound"), std::string::npos) << f.verdict;
  // Tight bounds: every failure is either at the capacity or below it.
  f.q_over_P = f.upper_bound = 0.5;
  judge_failure(f, 0.4995, false);
  EXPECT_TRUE(f.at_capacity) << f.verdict;
  judge_failure(f, 0.45, false);
  EXPECT_EQ(f.verdict.rfind("below the rigid capacity", 0), 0u) << f.verdict;
}
