// The scene jobs' progress events (study/events.hpp): the solvers' report structs as JSON
// and back, field for field.
#include "quasigran/study/events.hpp"

namespace qg::study::events {

using nlohmann::json;

json md_progress(const std::string& stage, const md::Progress& p) {
  const auto& e = p.equilibrium;
  return {{"stage", stage},
          {"kind", "progress"},
          {"steps", p.steps},
          {"time", p.time},
          {"wall_seconds", p.wall_seconds},
          {"steps_per_second", p.steps_per_second},
          {"pressure", p.pressure},
          {"solid_fraction", p.solid_fraction},
          {"contacts", p.contacts},
          {"equilibrium",
           {{"force", e.force}, {"torque", e.torque}, {"kinetic", e.kinetic}, {"stress", e.stress},
            {"force_tol", e.force_tol}, {"torque_tol", e.torque_tol}, {"kinetic_tol", e.kinetic_tol},
            {"stress_tol", e.stress_tol}}}};
}

md::Progress md_progress_of(const json& j) {
  md::Progress p;
  p.steps = j.at("steps").get<long>();
  p.time = j.at("time").get<double>();
  p.wall_seconds = j.at("wall_seconds").get<double>();
  p.steps_per_second = j.at("steps_per_second").get<double>();
  p.pressure = j.at("pressure").get<double>();
  p.solid_fraction = j.at("solid_fraction").get<double>();
  p.contacts = j.at("contacts").get<std::size_t>();
  const json& e = j.at("equilibrium");
  p.equilibrium.force = e.at("force").get<double>();
  p.equilibrium.torque = e.at("torque").get<double>();
  p.equilibrium.kinetic = e.at("kinetic").get<double>();
  p.equilibrium.stress = e.at("stress").get<double>();
  p.equilibrium.force_tol = e.at("force_tol").get<double>();
  p.equilibrium.torque_tol = e.at("torque_tol").get<double>();
  p.equilibrium.kinetic_tol = e.at("kinetic_tol").get<double>();
  p.equilibrium.stress_tol = e.at("stress_tol").get<double>();
  return p;
}

namespace {
const char* kind_name(md::PrepareStage::Kind k) {
  switch (k) {
    case md::PrepareStage::Kind::Gas: return "gas";
    case md::PrepareStage::Kind::Mixed: return "mixed";
    case md::PrepareStage::Kind::Compressing: break;
  }
  return "compressing";
}
}  // namespace

json prepare_stage(const md::PrepareStage& s) {
  return {{"stage", "prepare"},
          {"kind", "stage"},
          {"step", kind_name(s.kind)},
          {"protocol", std::string(1, s.protocol)},
          {"seed", s.seed},
          {"grains", s.grains},
          {"collisions_per_grain", s.collisions_per_grain},
          {"pressure", s.pressure},
          {"mu", s.mu},
          {"resumed", s.resumed}};
}

md::PrepareStage prepare_stage_of(const json& j) {
  md::PrepareStage s;
  const std::string step = j.at("step").get<std::string>();
  s.kind = step == "gas"     ? md::PrepareStage::Kind::Gas
           : step == "mixed" ? md::PrepareStage::Kind::Mixed
                             : md::PrepareStage::Kind::Compressing;
  s.protocol = j.at("protocol").get<std::string>().at(0);
  s.seed = j.at("seed").get<std::uint64_t>();
  s.grains = j.at("grains").get<std::size_t>();
  s.collisions_per_grain = j.at("collisions_per_grain").get<double>();
  s.pressure = j.at("pressure").get<double>();
  s.mu = j.at("mu").get<double>();
  s.resumed = j.at("resumed").get<bool>();
  return s;
}

json triaxial_start(const md::TriaxialStart& s) {
  return {{"stage", "triax"},
          {"kind", "start"},
          {"pressure", s.pressure},
          {"inertial_time", s.inertial_time},
          {"rate", s.rate},
          {"lateral_modulus", s.lateral_modulus},
          {"wave_crossing", s.wave_crossing}};
}

md::TriaxialStart triaxial_start_of(const json& j) {
  md::TriaxialStart s;
  s.pressure = j.at("pressure").get<double>();
  s.inertial_time = j.at("inertial_time").get<double>();
  s.rate = j.at("rate").get<double>();
  s.lateral_modulus = j.at("lateral_modulus").get<double>();
  s.wave_crossing = j.at("wave_crossing").get<double>();
  return s;
}

json triaxial_progress(const md::TriaxialProgress& p) {
  return {{"stage", "triax"},
          {"kind", "progress"},
          {"eps_a", p.eps_a},
          {"q_over_P", p.q_over_p},
          {"eps_v", p.eps_v},
          {"steps_per_second", p.steps_per_second},
          {"seconds_left", p.seconds_left}};
}

md::TriaxialProgress triaxial_progress_of(const json& j) {
  md::TriaxialProgress p;
  p.eps_a = j.at("eps_a").get<double>();
  p.q_over_p = j.at("q_over_P").get<double>();
  p.eps_v = j.at("eps_v").get<double>();
  p.steps_per_second = j.at("steps_per_second").get<double>();
  p.seconds_left = j.at("seconds_left").get<double>();
  return p;
}

json path_progress(const statics::PathProgress& p) {
  return {{"stage", "static path"},
          {"kind", "progress"},
          {"increment", p.increment},
          {"q_over_P", p.q_over_P},
          {"eps_a", p.eps_a},
          {"eps_v", p.eps_v},
          {"n_sliding", p.n_sliding},
          {"n_open", p.n_open},
          {"seconds", p.seconds},
          {"seconds_left", p.seconds_left}};
}

statics::PathProgress path_progress_of(const json& j) {
  statics::PathProgress p;
  p.increment = j.at("increment").get<std::size_t>();
  p.q_over_P = j.at("q_over_P").get<double>();
  p.eps_a = j.at("eps_a").get<double>();
  p.eps_v = j.at("eps_v").get<double>();
  p.n_sliding = j.at("n_sliding").get<int>();
  p.n_open = j.at("n_open").get<int>();
  p.seconds = j.at("seconds").get<double>();
  p.seconds_left = j.at("seconds_left").get<double>();
  return p;
}

void forward_triaxial(md::TriaxialSettings& test, const Hooks& hooks) {
  test.stop_requested = hooks.stop;
  if (!hooks.on_progress) return;
  test.on_start = [&hooks](const md::TriaxialStart& s) { hooks.on_progress(triaxial_start(s)); };
  test.on_progress = [&hooks](const md::TriaxialProgress& p) { hooks.on_progress(triaxial_progress(p)); };
}

void emit(const Hooks& hooks, const json& event) {
  if (hooks.on_progress) hooks.on_progress(event);
}

bool stop_raised(const Hooks& hooks) { return hooks.stop && hooks.stop->load(); }

}  // namespace qg::study::events
