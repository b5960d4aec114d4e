// Tests of the library jobs the CLI and Python share (quasigran/study/): option checks and
// defaults, the CSV table, and a stop flag raised before a path starts.
#include "quasigran/io/state_io.hpp"
#include "quasigran/study/statics_jobs.hpp"
#include "quasigran/study/table.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

using namespace qg;

namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string message_of(const study::StaticPathOptions& o) {
  try {
    study::path_settings(o);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(StudyJobs, PathOptionsDefaultToTheSolverSettings) {
  const statics::PathSettings d;
  const statics::PathSettings s = study::path_settings(study::StaticPathOptions{});
  EXPECT_EQ(s.q_max, d.q_max);
  EXPECT_EQ(s.dq, d.dq);
  EXPECT_EQ(s.deps, d.deps);
  EXPECT_EQ(s.tolerance, d.tolerance);
  EXPECT_EQ(s.max_increments, d.max_increments);
  EXPECT_EQ(s.relax_steps, d.relax_steps);
  EXPECT_EQ(s.strain_takeover, d.strain_takeover);
  EXPECT_EQ(s.control, d.control);
  study::StaticPathOptions o;
  o.q_max = 0.6;
  o.increments = 4;
  EXPECT_DOUBLE_EQ(study::path_settings(o).dq, 0.15);
}

TEST(StudyJobs, BadPathOptionsNameTheOption) {
  study::StaticPathOptions o;
  o.q_max = -1;
  EXPECT_EQ(message_of(o), "--q-max: value must be positive (got -1)");
  o = {};
  o.dq = 0.1;
  o.increments = 5;
  EXPECT_EQ(message_of(o), "static: give --dq or --increments, not both");
  o = {};
  o.q_max = 0.5;
  o.unload_at = {0.2, 0.7};
  EXPECT_EQ(message_of(o), "static: --unload-at values must be below --q-max");
  o = {};
  o.control = "mixed";
  EXPECT_NE(message_of(o).find("--control"), std::string::npos);
  o = {};
  o.tolerance = 1e-3;
  EXPECT_NE(message_of(o).find("--tolerance"), std::string::npos);
}

TEST(StudyJobs, TableCsvFormatsEachColumn) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("qg-table-" + std::to_string(getpid()) + ".csv")).string();
  study::Table t;
  t.add("x", "%.10g").values = {0.1, 1.0 / 3};
  t.add("n", "%.0f").values = {3, 12};
  t.add("r", "%.4g").values = {1.23456e-7, 0};
  study::write_csv(t, path);
  EXPECT_EQ(read_file(path), "x,n,r\n0.1,3,1.235e-07\n0.3333333333,12,0\n");
  std::filesystem::remove(path);
  t.columns[1].values.pop_back();
  EXPECT_THROW(study::write_csv(t, path), Error);
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(StudyJobs, StopRaisedBeforeThePathWritesItsFiles) {
  const State s = read_state(std::string(QG_DATA_DIR) + "/states/A-1-100000.state");
  const std::string dir = (std::filesystem::temp_directory_path() / ("qg-stop-" + std::to_string(getpid()))).string();
  std::filesystem::create_directories(dir);
  std::atomic<bool> stop{true};
  study::Hooks hooks;
  hooks.stop = &stop;
  study::StaticPathOptions o;
  o.q_max = 0.8;
  o.dq = 0.05;
  o.out = dir + "/p.csv";
  const study::StaticPathJobResult r = study::run_static_path(s, o, hooks);
  EXPECT_EQ(r.result.end, statics::PathEnd::Stopped);
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_EQ(r.records.rows(), r.result.records.size());
  EXPECT_TRUE(std::filesystem::exists(dir + "/p.csv"));
  EXPECT_EQ(r.summary["end"], "stopped");
  std::filesystem::remove_all(dir);
}
