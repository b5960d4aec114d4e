// Preparation protocols (SPEC §4): collision counting, determinism, A against C, bad parameters.
#include "quasigran/analysis/packing.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/md/gas.hpp"
#include "quasigran/md/prepare.hpp"

#include <gtest/gtest.h>
#include <algorithm>
#include <vector>

#include <filesystem>
#include <fstream>

using namespace qg;
namespace fs = std::filesystem;

namespace {

std::string temp_dir(const std::string& name) {
  const fs::path p = fs::path(testing::TempDir()) / ("qg-prepare-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p.string();
}

// Two grains in a cell, moving head-on along x: in a periodic cell they meet again and again;
// every meeting is one collision for each grain.
TEST(Prepare, CollisionCounterOnTwoGrainGas) {
  State s;
  const double L = 6e-3, a = 1e-3;
  s.cell.L = s.cell.L0 = Vec3::Constant(L);
  s.grains.add(Vec3(1e-3, 3e-3, 3e-3), a / 2);
  s.grains.add(Vec3(4e-3, 3e-3, 3e-3), a / 2);
  // mix_elastic_gas draws random velocities in 3D; two grains rarely meet then. Use the engine
  // directly with a head-on motion, the way mix_elastic_gas counts.
  s.material.mu = 0;
  for (auto& ax : s.control.axis) ax = {AxisMode::StrainRate, 0.0};
  s.grains.v[0] = Vec3(1.0, 0, 0);
  s.grains.v[1] = Vec3(-1.0, 0, 0);
  md::Settings set;
  set.dt = 1e-7;
  md::Engine e(s, set);
  // Gap 2 mm closing at 2 m/s: first meeting at 1 ms. After the elastic bounce the free length
  // on the other side (through the periodic boundary) is L - 2a = 4 mm: a meeting every 2 ms.
  e.run(static_cast<long>(0.0055 / 1e-7));  // t = 5.5 ms: meetings at ~1, 3, 5 ms
  EXPECT_EQ(e.contacts_created(), 3);
  EXPECT_NEAR(s.grains.v[0].norm(), 1.0, 1e-3);  // elastic
}

TEST(Prepare, MixingReachesTheCollisionTarget) {
  State s = md::random_gas(200, 0.3, 4);
  const double reached = md::mix_elastic_gas(s, 5.0, 4);
  EXPECT_GE(reached, 5.0);
  EXPECT_LT(reached, 6.0);  // counted every 100 steps: little overshoot
  for (const auto& v : s.grains.v) EXPECT_EQ(v.norm(), 0.0);
  EXPECT_EQ(s.material.mu, Material{}.mu);  // the material is restored
}

// A small protocol-A run to a single pressure (100 kPa), fast enough for a unit test.
md::PrepareSettings small_a(std::uint64_t seed, const std::string& dir) {
  md::PrepareSettings o;
  o.grains = 150;
  o.pressures = {100e3};
  o.seed = seed;
  o.out_dir = temp_dir(dir);
  return o;
}

TEST(Prepare, SameSeedGivesTheSameState) {
  md::PrepareSettings o = small_a(3, "seed-a");
  const auto first = md::prepare(o);
  o.out_dir = temp_dir("seed-b");
  const auto second = md::prepare(o);
  ASSERT_TRUE(first.at(0).equilibrium);
  const State a = read_state(first[0].file), b = read_state(second.at(0).file);
  ASSERT_EQ(a.grains.size(), b.grains.size());
  for (std::size_t k = 0; k < a.grains.size(); ++k) ASSERT_EQ(a.grains.x[k], b.grains.x[k]);
  // A carries the glass with mu = 0.3 but no tangential force (assembled without friction).
  EXPECT_EQ(a.material.mu, 0.3);
  for (const auto& c : a.contacts) EXPECT_EQ(c.ft.norm(), 0.0);
  // Verified independently of the engine: residuals from the saved contacts.
  const Residuals r = residuals(a, 100e3);
  EXPECT_LT(r.max_force, 1e-4);
  // A second call finds the state on disk and reuses it.
  const auto again = md::prepare(o);
  EXPECT_TRUE(again.at(0).reused);
  EXPECT_TRUE(first[0].info.ok()) << first[0].info.message;
  EXPECT_GT(first[0].info.iterations, 0);
  EXPECT_TRUE(again[0].info.ok());
  EXPECT_EQ(again[0].info.iterations, 0);  // read back, not run
}

// A stage whose budget runs out is kept under a name that says so, and the next call resumes it.
TEST(Prepare, UnfinishedStageIsKeptAndResumed) {
  md::PrepareSettings o = small_a(9, "resume");
  o.max_steps = 2000;
  const auto cut = md::prepare(o);
  ASSERT_EQ(cut.size(), 1u);
  EXPECT_FALSE(cut[0].equilibrium);
  EXPECT_EQ(cut[0].info.status, Status::BudgetExhausted) << cut[0].info.message;
  EXPECT_FALSE(cut[0].info.message.empty());
  EXPECT_EQ(cut[0].info.iterations, 2000);
  EXPECT_NE(cut[0].file.find(".unfinished.state"), std::string::npos);
  EXPECT_TRUE(fs::exists(cut[0].file));
  const std::string final_path = (fs::path(o.out_dir) / md::state_file_name('A', 9, 100e3)).string();
  EXPECT_FALSE(fs::exists(final_path));
  const State partial = read_state(cut[0].file);
  o.max_steps = 3'000'000;
  const auto done = md::prepare(o);
  ASSERT_TRUE(done.at(0).equilibrium);
  EXPECT_EQ(done[0].file, final_path);
  EXPECT_FALSE(fs::exists(cut[0].file));  // the unfinished state is gone once finished
  EXPECT_LT(residuals(read_state(final_path), 100e3).max_force, 1e-4);
  // Continued, not restarted, and the history is the whole stage's: the cut run's rows (from 0),
  // then the resumed run's, which start past the partial state's time (a restart from the gas
  // would start at 0 again); times increase throughout.
  std::ifstream history(final_path.substr(0, final_path.size() - 6) + ".history.csv");
  std::string line;
  std::getline(history, line);
  EXPECT_EQ(line, md::kHistoryHeader);
  std::vector<double> times;
  while (std::getline(history, line)) times.push_back(std::stod(line.substr(0, line.find(','))));
  ASSERT_GT(partial.time, 0.0);
  ASSERT_GE(times.size(), 3u);
  EXPECT_LT(times.front(), 0.1 * partial.time);
  const auto resumed = std::find_if(times.begin(), times.end(), [&](double t) { return t > partial.time; });
  ASSERT_NE(resumed, times.end());
  EXPECT_NE(resumed, times.begin());
  EXPECT_LE(*(resumed - 1), partial.time);
  for (std::size_t k = 1; k < times.size(); ++k) EXPECT_GT(times[k], times[k - 1]) << "row " << k;
}

// The shipped 500-grain ladders (data/states, made by `quasigran prepare`): A is much better
// connected than C at equal density.
TEST(Prepare, ShippedStatesAHasHigherCoordinationThanC) {
  for (const char* P : {"10000", "100000", "1e+06"}) {
    const State a = read_state(std::string(QG_DATA_DIR "/states/A-1-") + P + ".state");
    const State c = read_state(std::string(QG_DATA_DIR "/states/C-1-") + P + ".state");
    const double p = std::stod(P);
    for (const State* s : {&a, &c}) {
      const Mat3 sigma = contact_stress(*s) + kinetic_stress(*s);
      EXPECT_NEAR(sigma.trace() / 3, p, 1e-4 * p);
      const Residuals r = residuals(*s, p);
      EXPECT_LT(r.max_force, 1e-4);
      EXPECT_LT(r.max_torque, 1e-4);
    }
    const Coordination za = coordination(a), zc = coordination(c);
    EXPECT_GT(za.z_star, zc.z_star + 0.8) << P;
    EXPECT_GT(zc.rattler_fraction, za.rattler_fraction) << P;
    EXPECT_NEAR(solid_fraction(a), solid_fraction(c), 0.02) << P;
  }
}

TEST(Prepare, BadParametersAreRefused) {
  md::PrepareSettings o;
  o.out_dir = temp_dir("bad");
  o.grains = 1;
  EXPECT_THROW(md::prepare(o), Error);
  o.grains = 100;
  o.protocol = 'B';
  EXPECT_THROW(md::prepare(o), Error);
  o.protocol = 'A';
  o.pressures = {-5};
  EXPECT_THROW(md::prepare(o), Error);
  o.pressures = {100e3, 10e3};
  EXPECT_THROW(md::prepare(o), Error);
}

}  // namespace
