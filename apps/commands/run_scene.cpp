// run SCENE: a scene end to end. A TOML scene (data/scenes/*.toml) runs through the library's
// study::run_scene (jobs compress, triax, static_vs_md; docs/reference/scenes.md), with its
// progress on stderr, its summary lines on stdout and its plots made by the scripts; a Python
// scene (*.py) runs under python3 with the build tree's `quasigran` module on its path.
#include "commands/command.hpp"
#include "commands/progress.hpp"
#include "quasigran/core/types.hpp"
#include "quasigran/study/scene.hpp"
#include "quasigran/study/events.hpp"

#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

extern char** environ;

namespace qg::cli {

namespace fs = std::filesystem;
using nlohmann::json;
namespace ev = study::events;

namespace {

// One progress event of a scene job on stderr, in the wording of the solvers' printers
// (progress.cpp) and of the study's own lines.
void print_scene_event(const json& e) {
  const std::string stage = e.value("stage", ""), event = e.value("kind", "");
  if ((stage == "compress" || stage == "prepare") && event == "progress") return print_md_progress(ev::md_progress_of(e));
  if (stage == "prepare" && event == "stage") return print_prepare_stage(ev::prepare_stage_of(e));
  if (stage == "triax" && event == "start") return print_triaxial_start(ev::triaxial_start_of(e));
  if (stage == "triax" && event == "progress") return print_triaxial_progress(ev::triaxial_progress_of(e));
  if (stage == "static path" && event == "progress") return print_path_progress(ev::path_progress_of(e));
  if (stage == "study" && (event == "kept" || event == "run")) {
    const std::string what = event == "kept" ? ": results exist, kept" : " from " + e.at("state").get<std::string>();
    std::fprintf(stderr, "study: [%d/%zu] %s%s\n", e.at("run").get<int>(), e.at("runs").get<std::size_t>(),
                 e.at("name").get<std::string>().c_str(), what.c_str());
  } else if (stage == "study" && event == "preparing") {
    std::fprintf(stderr, "study: preparing %s (protocol %s, seed %llu, %zu grains)\n",
                 e.at("file").get<std::string>().c_str(), e.at("protocol").get<std::string>().c_str(),
                 e.at("seed").get<unsigned long long>(), e.at("grains").get<std::size_t>());
  } else if (stage == "static_vs_md" && event == "static") {
    std::fprintf(stderr, "static: %s to q/P = %g in steps of %g\n", e.at("state").get<std::string>().c_str(),
                 e.at("q_max").get<double>(), e.at("dq").get<double>());
  } else if (stage == "static_vs_md" && event == "md") {
    std::fprintf(stderr, "MD NCC: I = %g to eps_a = %.4g\n", e.at("inertia").get<double>(),
                 e.at("strain_max").get<double>());
  } else {
    std::fprintf(stderr, "%s: %s\n", stage.c_str(), e.dump().c_str());
  }
}

// A plotting script on its argument; a failure is a warning: the data files are complete.
bool plot(const std::string& script, const std::string& arg) {
  const std::string command = std::string(QG_SCRIPTS_DIR) + "/" + script + " '" + arg + "'";
  if (std::system(command.c_str()) == 0) return true;
  std::fprintf(stderr, "%swarning: plotting failed (%s)%s\n", script == "plot_study.py" ? "study: " : "",
               command.c_str(), script == "plot_study.py" ? "; the CSVs are complete" : "");
  return false;
}

int finish_compress(const study::SceneCompressResult& r) {
  std::fprintf(stderr, "%s after %ld steps (%.1f s): wrote %s\n",
               r.equilibrium ? "equilibrium" : (r.stopped ? "stopped" : "step budget exhausted, NOT in equilibrium"),
               r.steps, r.wall_seconds, r.state_file.c_str());
  print_info(r.state, false);
  return r.equilibrium ? 0 : 2;
}

int finish_triax_study(const study::TriaxStudyResult& r) {
  if (r.stopped) {
    std::fprintf(stderr, "study: stopped; %zu of %zu runs done (run the scene again to go on)\n", r.done, r.runs);
    return 2;
  }
  plot("plot_study.py", r.index_path);
  std::fprintf(stderr, "study: %zu runs; index %s\n", r.done, r.index_path.c_str());
  return 0;
}

int finish_static_vs_md(const study::StaticVsMdResult& r) {
  const fs::path out = r.out;
  plot("plot_static_vs_md.py", out.string());
  const auto& last = r.path.records.back();
  const auto& a = r.agreement;
  std::printf("state            %s\n", r.report.at("state").get<std::string>().c_str());
  std::printf("static solver    %s at q/P = %.4f: eps_a %.5g, eps_v %.5g, %zu increments, %.1f s\n",
              statics::to_string(r.path.end), r.path.q_end, last.eps_a, last.eps_v, r.path.records.size() - 1,
              r.path.seconds);
  std::printf("MD NCC           I = %g, %ld steps, %.1f s\n", r.md_inertia, r.md.info.iterations, r.md.info.seconds);
  std::printf("E_m              %.5g MPa (moduli) vs %.5g MPa (MD initial slope): ratio %.4f\n", a.E_m / 1e6,
              a.md_slope / 1e6, a.ratio);
  std::printf("agreement        max |q/P static - q/P MD| = %.4f (at q/P = %.3f) over the static path\n",
              a.max_abs_q_difference, a.at_q_over_P);
  std::printf("figure           %s\n", (out / "static_vs_md.png").c_str());
  return r.reached_q_max() ? 0 : 2;
}

// A Python scene: python3 SCENE with the build tree's python package directory (QG_PYTHON_DIR,
// where the `quasigran` module is built) first on PYTHONPATH; an installed build has no such
// directory and leaves PYTHONPATH alone (the module is then found where it was installed).
// Returns the script's exit status (128 + the signal when a signal ended it).
int run_python_scene(const std::string& path) {
  if (!fs::exists(path)) throw Error("cannot open scene file '" + path + "'");
  std::vector<std::string> env;
  const char* old = std::getenv("PYTHONPATH");
  for (char** e = environ; *e; ++e)
    if (std::strncmp(*e, "PYTHONPATH=", 11) != 0) env.emplace_back(*e);
  const std::string dir = QG_PYTHON_DIR;
  std::string pythonpath = fs::is_directory(dir) ? dir : "";
  if (old && *old) pythonpath += (pythonpath.empty() ? "" : ":") + std::string(old);
  if (!pythonpath.empty()) env.push_back("PYTHONPATH=" + pythonpath);
  std::vector<char*> envp;
  for (auto& e : env) envp.push_back(e.data());
  envp.push_back(nullptr);
  std::string python = "python3", script = path;
  char* argv[] = {python.data(), script.data(), nullptr};
  pid_t pid = 0;
  if (const int err = posix_spawnp(&pid, "python3", nullptr, nullptr, argv, envp.data()))
    throw Error("run: cannot start python3 for the Python scene '" + path + "': " + std::strerror(err) +
                (err == ENOENT ? " (python3 is not on PATH)" : ""));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) throw Error(std::string("run: waiting for python3: ") + std::strerror(errno));
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return WEXITSTATUS(status);
}

int run_toml_scene(const std::string& path) {
  study::Hooks hooks;
  hooks.on_progress = print_scene_event;
  hooks.stop = &g_stop;
  const study::SceneOutcome o = study::run_scene(path, hooks);
  if (const auto* c = std::get_if<study::SceneCompressResult>(&o.result)) return finish_compress(*c);
  if (const auto* t = std::get_if<study::TriaxStudyResult>(&o.result)) return finish_triax_study(*t);
  return finish_static_vs_md(std::get<study::StaticVsMdResult>(o.result));
}

}  // namespace

Command add_run_command(CLI::App& app) {
  auto input = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand("run", "run a scene end to end: a TOML scene file or a Python script");
  cmd->add_option("SCENE", *input, "scene file (data/scenes/*.toml) or Python script (*.py)")->required();
  return {cmd, [input] {
            return fs::path(*input).extension() == ".py" ? run_python_scene(*input) : run_toml_scene(*input);
          }};
}

}  // namespace qg::cli
