// Snapshots of the MD triaxial test (issue 5: the state at a load reversal; issue 6: states along
// the path): written when asked, exact round trip, the same stress as the CSV row of that
// instant, the run itself unperturbed, and a relaxed copy the static solver accepts.
#include "quasigran/analysis/packing.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/md/triaxial.hpp"
#include "quasigran/statics/network.hpp"
#include "state_compare.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

using namespace qg;
using namespace qg::test;
namespace fs = std::filesystem;

namespace {

// The shipped states carry zeta = 0; the studies (and relaxation) use 0.7.
State shipped_c() {
  State s = read_state(std::string(QG_DATA_DIR) + "/states/C-1-100000.state");
  s.material.zeta = 0.7;
  return s;
}

// C at 100 kPa, loaded to eps_a = 2e-4 (q/P ~ 0.2) and unloaded to q = 0, at I = 1e-4.
md::TriaxialSettings reversal_test() {
  md::TriaxialSettings o;
  o.inertia = 1e-4;
  o.strain_max = 1e-3;
  o.reverse_at = {2e-4};
  o.progress_seconds = 0;
  return o;
}

struct Saved {
  State state;
  md::TriaxialSnapshot snap;
  md::TriaxialRow row;
};

Mat3 full_stress(const State& s) { return contact_stress(s) + kinetic_stress(s); }


}  // namespace

// One snapshot at the reversal, path snapshots every 5e-5 of strain travelled; each has the stress
// of its CSV row; the run is bitwise the one without snapshots.
TEST(TriaxSnapshots, ReversalAndPathSnapshotsMatchTheirRows) {
  State s = shipped_c();
  State plain = s;
  auto o = reversal_test();
  o.snapshot_at_reversals = true;
  o.snapshot_every = 5e-5;
  std::vector<Saved> saved;
  o.on_snapshot = [&](const State& st, const md::TriaxialSnapshot& snap, const md::TriaxialRow& row) {
    saved.push_back({st, snap, row});
  };
  const auto r = md::run_triaxial(s, o);
  ASSERT_EQ(r.end, md::TriaxialEnd::QBackToZero);

  int reversals = 0, path = 0;
  double travelled = 0;
  for (std::size_t k = 1; k < r.rows.size(); ++k) travelled += std::abs(r.rows[k].eps_a - r.rows[k - 1].eps_a);
  for (const auto& sv : saved) {
    ASSERT_LT(sv.snap.row, r.rows.size());
    const md::TriaxialRow& row = r.rows[sv.snap.row];
    EXPECT_EQ(row.time, sv.row.time);
    EXPECT_EQ(row.time, sv.state.time);
    // The state's stress (elastic contact forces + velocities) plus the viscous part is the row's.
    const Mat3 sig = full_stress(sv.state) + sv.snap.viscous_stress;
    EXPECT_NEAR(sig(0, 0) / r.pressure, row.sigma1 / r.pressure, 1e-12);
    EXPECT_NEAR(sig(1, 1) / r.pressure, row.sigma2 / r.pressure, 1e-12);
    EXPECT_NEAR(sig(2, 2) / r.pressure, row.sigma3 / r.pressure, 1e-12);
    // Viscous stress at I = 1e-4, zeta = 0.7: small, but not negligible against 1e-4 P.
    EXPECT_LT(sv.snap.viscous_stress.cwiseAbs().maxCoeff() / r.pressure, 1e-2);
    if (sv.snap.reversal) {
      ++reversals;
      EXPECT_EQ(sv.snap.index, 1);
      EXPECT_EQ(row.branch, 1);  // the reversal row starts the unloading branch
      EXPECT_GE(row.eps_a, 2e-4);
      EXPECT_EQ(r.summary()["reversals"][0]["eps_a"].get<double>(), row.eps_a);
    } else {
      EXPECT_EQ(sv.snap.index, ++path);
    }
  }
  EXPECT_EQ(reversals, 1);
  // Strain travelled: 2e-4 up and most of it down again (C unloads along a steep line).
  EXPECT_NEAR(path, std::floor(travelled / 5e-5), 1.0);
  EXPECT_GE(path, 4);

  // The same test without snapshots: same steps, same end state, bit for bit.
  const auto r0 = md::run_triaxial(plain, reversal_test());
  EXPECT_EQ(r0.info.iterations, r.info.iterations);
  EXPECT_EQ(r0.rows.back().eps_a, r.rows.back().eps_a);
  EXPECT_EQ(r0.rows.back().sigma1, r.rows.back().sigma1);
  expect_same_state(plain, s);
}

// Written with the native writer, a snapshot reads back exactly; its relaxed copy passes the
// static solver's equilibrium check, the snapshot itself is untouched.
TEST(TriaxSnapshots, RoundTripAndRelaxedCopy) {
  State s = shipped_c();
  auto o = reversal_test();
  o.snapshot_at_reversals = true;
  std::vector<Saved> saved;
  o.on_snapshot = [&](const State& st, const md::TriaxialSnapshot& snap, const md::TriaxialRow& row) {
    saved.push_back({st, snap, row});
  };
  const auto r = md::run_triaxial(s, o);
  ASSERT_EQ(saved.size(), 1u);
  const fs::path dir = fs::temp_directory_path() / ("qg-snap-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string file = (dir / "rev-1.state").string();
  write_state(saved[0].state, file);
  const State back = read_state(file);
  expect_same_state(saved[0].state, back);
  EXPECT_EQ(back.material.mu, saved[0].state.material.mu);

  const State before = back;
  const md::RelaxResult relaxed = md::relax_at_fixed_axial_strain(back, r.pressure, 200000);
  ASSERT_TRUE(relaxed.info.ok()) << "force " << relaxed.report.force << " torque " << relaxed.report.torque;
  expect_same_state(before, back);
  EXPECT_EQ(relaxed.state.cell.L[0], back.cell.L[0]);  // axial strain frozen
  EXPECT_NO_THROW(statics::require_equilibrium(relaxed.state));
  const Mat3 sig = full_stress(relaxed.state);
  EXPECT_NEAR(sig(1, 1) / r.pressure, 1.0, 2e-4);
  EXPECT_NEAR(sig(2, 2) / r.pressure, 1.0, 2e-4);
  // Relaxing moves the deviator only a little (the unrelaxed q is the CSV row's).
  const double q = (sig(0, 0) - 0.5 * (sig(1, 1) + sig(2, 2))) / r.pressure;
  EXPECT_NEAR(q, saved[0].row.q_over_p, 0.05);
  fs::remove_all(dir);
}

// The command line: --state-at-reversal and --save-states-* write the files and their index; the
// reversal state's stress is the CSV row's at the reversal; --relax-saved-states adds copies the
// static solver accepts.
// A stop request ends a relaxation where MD is: before a step when it is raised first (the cell
// untouched, the strain not applied), and at its next 50-step check when it is raised during a
// relaxation that would not end otherwise (force tolerance 0, a budget of 1e12 steps).
TEST(TriaxSnapshots, RelaxationEndsOnAStopRequest) {
  const State s = read_state(std::string(QG_DATA_DIR) + "/states/A-1-100000.state");
  const double P = 1e5;
  std::atomic<bool> stop{true};
  const md::RelaxResult before = md::relax_at_fixed_axial_strain(s, P, 1000000, {}, 0.5e-4, 1e-4, 1e-5, &stop);
  EXPECT_EQ(before.info.status, Status::Stopped) << before.info.message;
  EXPECT_EQ(before.info.iterations, 0);
  EXPECT_EQ(before.state.cell.L[0], s.cell.L[0]);
  stop = false;
  std::thread raiser([&stop] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    stop = true;
  });
  const md::RelaxResult during = md::relax_at_fixed_axial_strain(s, P, 1000000000000L, {}, 0.0, 0.0, 1e-5, &stop);
  raiser.join();
  EXPECT_EQ(during.info.status, Status::Stopped) << during.info.message;
  EXPECT_EQ(during.info.iterations % 50, 0);
  EXPECT_NE(during.info.message.find("stop requested"), std::string::npos) << during.info.message;
}

TEST(TriaxSnapshots, CommandLineWritesStatesAndIndex) {
  const fs::path dir = fs::temp_directory_path() / ("qg-snapcli-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string cmd = std::string(QG_CLI) + " triax " + QG_DATA_DIR + "/states/C-1-100000.state" +
                          " --zeta 0.7 --inertia 1e-4 --strain-max 1e-3 --reverse-at 2e-4 --out " + (dir / "t.csv").string() +
                          " --state-at-reversal " + (dir / "rev").string() + " --save-states-at 5e-5,1e-4" +
                          " --save-states-prefix " + (dir / "path").string() + " --relax-saved-states 200000 2>" +
                          (dir / "log").string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  ASSERT_TRUE(fs::exists(dir / "rev-1.state"));
  ASSERT_TRUE(fs::exists(dir / "rev-1.relaxed.state"));
  ASSERT_TRUE(fs::exists(dir / "path-0001.state"));
  ASSERT_TRUE(fs::exists(dir / "path-0002.state"));
  EXPECT_FALSE(fs::exists(dir / "path-0003.state"));
  ASSERT_TRUE(fs::exists(dir / "rev.index.csv"));
  ASSERT_TRUE(fs::exists(dir / "path.index.csv"));

  // CSV row at the reversal: the first row of branch 1.
  std::ifstream csv(dir / "t.csv");
  std::string line;
  std::getline(csv, line);
  std::vector<double> rev;
  while (std::getline(csv, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), 13u);
    if (v[12] == 1) {
      rev = v;
      break;
    }
  }
  ASSERT_FALSE(rev.empty());
  // The index lists the reversal with its row, strain and the viscous stress the state lacks.
  std::ifstream idx(dir / "rev.index.csv");
  std::getline(idx, line);
  EXPECT_EQ(line.rfind("file,kind,index,step,row,branch,time,eps_a,eps_v,sigma_1,sigma_2,sigma_3,q_over_P,z,"
                       "z_star,viscous_sigma_1,viscous_sigma_2,viscous_sigma_3,",
                       0),
            0u);
  std::getline(idx, line);
  EXPECT_EQ(line.rfind("rev-1.state,reversal,1,", 0), 0u) << line;
  std::vector<std::string> f;
  {
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
  }
  ASSERT_GE(f.size(), 18u);
  EXPECT_EQ(std::stod(f[6]), rev[0]);  // time
  EXPECT_EQ(std::stod(f[7]), rev[1]);  // eps_a
  const State s = read_state((dir / "rev-1.state").string());
  const Mat3 sig = full_stress(s);
  EXPECT_EQ(s.time, rev[0]);
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(std::stod(f[9 + a]), rev[3 + a]);
    EXPECT_NEAR((sig(a, a) + std::stod(f[15 + a])) / rev[4], rev[3 + a] / rev[4], 1e-12) << a;
  }
  EXPECT_NO_THROW(statics::require_equilibrium(read_state((dir / "rev-1.relaxed.state").string())));
  fs::remove_all(dir);
}
