#pragma once
// Running a scene (a TOML file, docs/reference/scenes.md): its `job` read into that job's
// settings, then run. The jobs: `compress` (scene_compress.hpp), `triax` (triax_study.hpp),
// `static_vs_md` (static_vs_md.hpp). The command-line tool's `run` and Python's run_scene call
// this; plots are theirs to make (the library prints and plots nothing).
#include "quasigran/io/scene.hpp"
#include "quasigran/study/hooks.hpp"
#include "quasigran/study/scene_compress.hpp"
#include "quasigran/study/static_vs_md.hpp"
#include "quasigran/study/triax_study.hpp"

#include <nlohmann/json.hpp>
#include <string>
#include <variant>

namespace qg::study {

// The scene's job: "compress" when it names none; throws Error on an unknown job.
std::string scene_job(const Scene& scene);

// A scene's keys read into a job's settings, over the settings' defaults. Each refuses keys the
// job does not know (naming key and line) and values of the wrong type or out of range.
SceneCompressSettings compress_settings(const Scene& scene);
TriaxStudySettings triax_study_settings(const Scene& scene);
StaticVsMdSettings static_vs_md_settings(const Scene& scene);

struct SceneOutcome {
  std::string job;
  // 0: the job reached its goal; 2: it ran but did not (compression short of equilibrium, a
  // static path that ended before q_max, a stopped study: rerun to go on).
  int status = 0;
  nlohmann::json summary;  // the JSON the job wrote: state.summary.json, index.json, static_vs_md.json
  std::variant<SceneCompressResult, TriaxStudyResult, StaticVsMdResult> result;
};

// Reads the scene file and runs its job.
SceneOutcome run_scene(const std::string& path, const Hooks& hooks);

}  // namespace qg::study
