#pragma once
// Progress lines on stderr for the long subcommands (capacity, indeterminacy). The library
// reports through a qg::ProgressCallback; a StderrProgress keeps the latest report, and a thread
// of its own prints it every `interval` seconds while the computation runs, so that a single
// long library call (one QR factorization) is covered too, and a run shorter than `interval`
// prints nothing.
#include "quasigran/core/progress.hpp"

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace qg::statics {
struct PathProgress;
}
namespace qg::md {
struct Progress;
struct PrepareStage;
struct TriaxialStart;
struct TriaxialProgress;
}

namespace qg::cli {

// The static path's progress line (statics::PathSettings::on_progress, which the library calls
// every progress_seconds): where the path is and, under stress control, the time left.
void print_path_progress(const statics::PathProgress& p);

// The MD lines on stderr, one per library report (md::format_progress and friends):
// md::RunSettings/PrepareSettings::on_progress, PrepareSettings::on_stage, TriaxialSettings::on_start
// and ::on_progress.
void print_md_progress(const md::Progress& p);
void print_prepare_stage(const md::PrepareStage& s);
void print_triaxial_start(const md::TriaxialStart& s);
void print_triaxial_progress(const md::TriaxialProgress& p);

class StderrProgress {
 public:
  // format: the line for one report, after "<prefix>: " and before ", <elapsed> s".
  using Format = std::function<std::string(const Progress&)>;
  StderrProgress(std::string prefix, Format format, double interval_seconds = 5.0);
  ~StderrProgress();
  StderrProgress(const StderrProgress&) = delete;
  StderrProgress& operator=(const StderrProgress&) = delete;
  // The callback to hand to the library; valid while this object lives.
  ProgressCallback callback();
  // Subsequent lines name this prefix (e.g. the next state of a list).
  void set_prefix(std::string prefix);

 private:
  void print_loop();

  std::string prefix_;
  Format format_;
  std::chrono::duration<double> interval_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::mutex mutex_;
  std::condition_variable wake_;
  bool has_report_ = false, done_ = false;
  Progress last_;
  std::string stage_;  // last_.stage, copied: the library's string need not outlive the call
  std::thread printer_;
};

}  // namespace qg::cli
