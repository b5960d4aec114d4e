// The MD jobs (study/md_jobs.hpp): their tables write the same bytes as the md CSV writers, a
// stopped compression leaves its .unfinished state and says so, the events carry what the CLI
// prints, and bad option values are refused with the option's name.
#include "quasigran/study/events.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/md/gas.hpp"
#include "quasigran/study/md_jobs.hpp"
#include "quasigran/study/scene_compress.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <numbers>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

using namespace qg;
namespace fs = std::filesystem;

namespace {

std::string temp_path(const std::string& name) {
  const fs::path dir = fs::path(testing::TempDir()) / ("qg-md-jobs-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return (dir / name).string();
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(MdJobs, TablesWriteTheBytesOfTheMdWriters) {
  std::vector<md::TriaxialRow> rows;
  for (int k = 0; k < 5; ++k) {
    const double x = 0.1 * k + 1.0 / 3.0;
    rows.push_back({x, 1e-5 * x, -3e-6 * x, 1e5 + x, 1e5 - x, 1e5, x / 7, 5.5 + x, 6.1, 0.25 * x, 1e-9 * x,
                    1e-5, k / 2});
  }
  md::write_triaxial_csv(rows, temp_path("md.csv"));
  const study::Table t = study::triaxial_table(rows);
  study::write_csv(t, temp_path("job.csv"));
  EXPECT_EQ(slurp(temp_path("md.csv")), slurp(temp_path("job.csv")));
  ASSERT_EQ(t.columns.size(), 13u);
  EXPECT_EQ(t.columns[6].name, "q_over_P");
  EXPECT_EQ(t.columns.back().values[4], 2.0);

  std::vector<md::HistoryRow> history{{0.0, 0.3, 12.5, 0.0, 1e-3}, {1e-4 / 3, 0.31, 1.0 / 3, 2.5, 1e-7}};
  md::write_history_csv(history, temp_path("md-history.csv"));
  study::write_csv(study::history_table(history), temp_path("job-history.csv"));
  EXPECT_EQ(slurp(temp_path("md-history.csv")), slurp(temp_path("job-history.csv")));
}

// A stop flag raised before the run: the compression stops at its first check, writes the
// .unfinished state, its history and a summary that says it was stopped, and returns 2.
// The gas defaults live in md::GasSettings, with the values docs/reference/gas.md gives: the gas
// job with no option set draws md::random_gas's gas of those settings (its default diameter
// included), and the compress scene's gas and protocol A's starting gas read the same.
TEST(MdJobs, GasDefaultsAreMdGasSettings) {
  const md::GasSettings d;
  EXPECT_EQ(d.grains, 500u);
  EXPECT_EQ(d.solid_fraction, 0.3);
  EXPECT_EQ(d.seed, 1u);
  EXPECT_EQ(d.diameter, 1e-3);

  const study::GasOptions g;
  EXPECT_EQ(g.grains, d.grains);
  EXPECT_EQ(g.solid_fraction, d.solid_fraction);
  EXPECT_EQ(g.seed, d.seed);
  EXPECT_FALSE(g.diameter.has_value());
  const State job = study::run_gas(g).state;
  const State lib = md::random_gas(d.grains, d.solid_fraction, d.seed);
  ASSERT_EQ(job.grains.size(), d.grains);
  ASSERT_EQ(lib.grains.size(), d.grains);
  EXPECT_EQ(job.cell.L, lib.cell.L);
  for (std::size_t i = 0; i < d.grains; ++i) {
    EXPECT_EQ(job.grains.r[i], d.diameter / 2) << i;
    EXPECT_EQ(lib.grains.r[i], d.diameter / 2) << i;
    EXPECT_EQ(job.grains.x[i], lib.grains.x[i]) << i;
  }
  const double grain_volume = static_cast<double>(d.grains) * std::numbers::pi * std::pow(d.diameter, 3) / 6;
  EXPECT_NEAR(grain_volume / job.cell.volume(), d.solid_fraction, 1e-12);

  const study::SceneCompressSettings s;
  EXPECT_EQ(s.grains, d.grains);
  EXPECT_EQ(s.seed, d.seed);
  EXPECT_EQ(s.solid_fraction, d.solid_fraction);
  EXPECT_EQ(s.sizes.kind, SizeDistribution::Kind::Monodisperse);
  EXPECT_EQ(s.sizes.d1, d.diameter);

  const md::PrepareSettings p;
  EXPECT_EQ(p.gas_solid_fraction, d.solid_fraction);
  EXPECT_EQ(p.sizes.kind, SizeDistribution::Kind::Monodisperse);
  EXPECT_EQ(p.sizes.d1, d.diameter);
}

TEST(MdJobs, StoppedCompressionLeavesItsUnfinishedState) {
  study::GasOptions g;
  g.grains = 60;
  g.seed = 3;
  const State gas = study::run_gas(g).state;
  EXPECT_EQ(gas.grains.size(), 60u);
  std::atomic<bool> stop{true};
  study::CompressOptions o;
  o.out = temp_path("stopped.state");
  const auto r = study::run_compress(gas, o, {nullptr, &stop});
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_EQ(r.md.info.status, Status::Stopped);
  EXPECT_EQ(r.state_file, temp_path("stopped.unfinished.state"));
  EXPECT_TRUE(fs::exists(r.state_file));
  EXPECT_FALSE(fs::exists(o.out));
  EXPECT_TRUE(r.summary["stopped_by_signal"].get<bool>());
  EXPECT_EQ(r.summary["state_file"], r.state_file);
  EXPECT_EQ(slurp(temp_path("stopped.history.csv")).substr(0, 5), "time,");
  EXPECT_EQ(read_state(r.state_file).grains.size(), 60u);
}

TEST(MdJobs, EventsRoundTripTheCliFigures) {
  md::Progress p;
  p.steps = 1200;
  p.time = 1.5e-3;
  p.pressure = 99e3;
  p.solid_fraction = 0.61;
  p.contacts = 321;
  p.equilibrium.force = 2e-4;
  p.steps_per_second = 1e5;
  const auto e = study::events::md_progress("compress", p);
  EXPECT_EQ(e["stage"], "compress");
  EXPECT_EQ(md::format_progress(study::events::md_progress_of(e)), md::format_progress(p));
  md::PrepareStage s;
  s.kind = md::PrepareStage::Kind::Mixed;
  s.protocol = 'C';
  s.seed = 4;
  s.collisions_per_grain = 50.5;
  EXPECT_EQ(md::format_prepare_stage(study::events::prepare_stage_of(study::events::prepare_stage(s))), md::format_prepare_stage(s));
}

TEST(MdJobs, BadValuesNameTheirOption) {
  EXPECT_THROW(study::parse_seeds("5-x"), Error);
  try {
    study::parse_size_option("normal:1:2");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--size-distribution: "), std::string::npos);
  }
  EXPECT_EQ(study::parse_seeds("1-3,7"), (std::vector<std::uint64_t>{1, 2, 3, 7}));
  study::PrepareOptions o;
  o.protocol = "B";
  o.out = temp_path("prep");
  EXPECT_THROW(study::run_prepare(o), Error);
  study::TriaxOptions t;
  t.save_states_every = 1e-3;  // without a prefix
  t.out = temp_path("t.csv");
  EXPECT_THROW(study::run_triax(read_state(QG_DATA_DIR "/states/A-1-100000.state"), "", t), Error);
}

}  // namespace
