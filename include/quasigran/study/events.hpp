#pragma once
// The progress events of the scene jobs (study::Hooks::on_progress): each solver report as a JSON
// object with "stage" (what runs: "compress", "prepare", "triax", "static path", "study",
// "static_vs_md") and "kind" ("progress", "start", "stage", ...), the other keys the report's
// figures. The *_of functions read an event back into the solver's struct, so that a printer can
// use the solver's own wording (md::format_progress and friends).
#include "quasigran/md/prepare.hpp"
#include "quasigran/md/run.hpp"
#include "quasigran/md/triaxial.hpp"
#include "quasigran/statics/incremental.hpp"
#include "quasigran/study/hooks.hpp"

#include <nlohmann/json.hpp>
#include <string>

namespace qg::study::events {

// An MD compression's report (md::RunSettings::on_progress), stage "compress" or "prepare".
nlohmann::json md_progress(const std::string& stage, const md::Progress& p);
md::Progress md_progress_of(const nlohmann::json& e);

// A preparation stage starting (md::PrepareSettings::on_stage): stage "prepare", event "stage".
nlohmann::json prepare_stage(const md::PrepareStage& s);
md::PrepareStage prepare_stage_of(const nlohmann::json& e);

// A triaxial test's start and progress: stage "triax", events "start" and "progress".
nlohmann::json triaxial_start(const md::TriaxialStart& s);
md::TriaxialStart triaxial_start_of(const nlohmann::json& e);
nlohmann::json triaxial_progress(const md::TriaxialProgress& p);
md::TriaxialProgress triaxial_progress_of(const nlohmann::json& e);

// A static path's progress: stage "static path", event "progress".
nlohmann::json path_progress(const statics::PathProgress& p);
statics::PathProgress path_progress_of(const nlohmann::json& e);

// Hands `event` to hooks.on_progress when there is one.
void emit(const Hooks& hooks, const nlohmann::json& event);
// Sends a triaxial test's start and progress reports to hooks.on_progress as events (and its
// stop flag to the test), for every job that runs one.
void forward_triaxial(md::TriaxialSettings& test, const Hooks& hooks);
// Whether hooks.stop is set and raised.
bool stop_raised(const Hooks& hooks);

}  // namespace qg::study::events
