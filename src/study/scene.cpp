// Scenes read into the jobs' settings, and run (study/scene.hpp). The settings structs hold the
// defaults; a reader overrides only the keys the scene gives.
#include "quasigran/study/scene.hpp"

#include "quasigran/core/types.hpp"

#include <filesystem>

namespace qg::study {

namespace fs = std::filesystem;

std::string scene_job(const Scene& scene) {
  const std::string job = scene.text("job", "compress");
  if (job != "compress" && job != "triax" && job != "static_vs_md")
    throw Error(scene.path() + ": unknown job '" + job + "' (known: compress, triax, static_vs_md)");
  return job;
}

namespace {

// The scene's `size_distribution` (SizeDistribution's text form), else `fallback`.
SizeDistribution scene_sizes(const Scene& scene, const SizeDistribution& fallback) {
  if (!scene.has("size_distribution")) return fallback;
  try {
    return SizeDistribution::parse(scene.text("size_distribution", ""));
  } catch (const Error& e) {
    throw Error(scene.where("size_distribution") + ": " + e.what());
  }
}

// A count or seed: an integer of at least `min`.
long at_least(const Scene& scene, const std::string& key, long fallback, long min) {
  const long v = scene.integer(key, fallback);
  if (v < min) throw Error(scene.where(key) + " must be at least " + std::to_string(min));
  return v;
}

}  // namespace

SceneCompressSettings compress_settings(const Scene& scene) {
  scene.require_known({"job", "grains", "seed", "solid_fraction", "diameter", "size_distribution", "pressure",
                       "mu", "zeta", "max_steps", "control_inertia", "out"});
  SceneCompressSettings s;
  s.grains = static_cast<std::size_t>(at_least(scene, "grains", static_cast<long>(s.grains), 2));
  s.seed = static_cast<std::uint64_t>(at_least(scene, "seed", static_cast<long>(s.seed), 0));
  s.solid_fraction = scene.number("solid_fraction", s.solid_fraction);
  if (scene.has("diameter") && scene.has("size_distribution"))
    throw Error(scene.where("size_distribution") + ": give either 'diameter' or 'size_distribution'");
  if (scene.has("diameter")) s.sizes = SizeDistribution::monodisperse(scene.number("diameter", 0));
  s.sizes = scene_sizes(scene, s.sizes);
  s.pressure = scene.number("pressure", s.pressure);
  s.mu = scene.number("mu", s.mu);
  s.zeta = scene.number("zeta", s.zeta);
  s.max_steps = scene.integer("max_steps", s.max_steps);
  s.control_inertia = scene.number("control_inertia", s.control_inertia);
  s.out = scene.text("out", s.out);
  return s;
}

TriaxStudySettings triax_study_settings(const Scene& scene) {
  scene.require_known({"job", "title", "state", "grains", "size_distribution", "seeds", "protocols", "pressures",
                       "inertia", "zeta", "ncc", "mu", "strain_max", "reverse_at", "states", "ladder",
                       "prepare_max_steps", "out", "plot_rescaled", "plot_strain_max", "control_bandwidth"});
  TriaxStudySettings s;
  s.scene = scene.path();
  s.state = scene.text("state", "");
  if (scene.has("state") && !fs::exists(s.state))
    throw Error(scene.where("state") + ": no such state file '" + s.state + "'");
  s.title = scene.text("title", s.title);
  s.grains = static_cast<std::size_t>(at_least(scene, "grains", static_cast<long>(s.grains), 2));
  s.sizes = scene_sizes(scene, s.sizes);
  if (scene.has("seeds")) {
    s.seeds.clear();
    for (const long seed : scene.integers("seeds", {}))
      if (seed < 0) throw Error(scene.where("seeds") + ": seeds are integers >= 0");
      else s.seeds.push_back(static_cast<std::uint64_t>(seed));
  }
  if (scene.has("protocols")) {
    s.protocols.clear();
    for (const auto& p : scene.list("protocols", {}))
      if (p != "A" && p != "C") throw Error(scene.where("protocols") + ": unknown protocol '" + p + "' (known: A, C)");
      else s.protocols.push_back(p[0]);
  }
  s.pressures = scene.numbers("pressures", s.pressures);
  s.inertia = scene.numbers("inertia", s.inertia);
  s.zeta = scene.numbers("zeta", s.zeta);
  s.ncc = scene.flags("ncc", s.ncc);
  s.mu = scene.number("mu", s.mu);
  s.strain_max = scene.number("strain_max", s.strain_max);
  s.reverse_at = scene.numbers("reverse_at", s.reverse_at);
  s.control_bandwidth = scene.number("control_bandwidth", s.control_bandwidth);
  s.states = scene.text("states", s.states);
  s.ladder = scene.numbers("ladder", s.ladder);
  s.prepare_max_steps = scene.integer("prepare_max_steps", s.prepare_max_steps);
  s.out = scene.text("out", s.out);
  s.plot_rescaled = scene.flag("plot_rescaled", s.plot_rescaled);
  if (scene.has("plot_strain_max")) s.plot_strain_max = scene.number("plot_strain_max", 0);
  return s;
}

StaticVsMdSettings static_vs_md_settings(const Scene& scene) {
  scene.require_known({"job", "state", "static.q_max", "static.dq", "md.inertia", "md.zeta", "out"});
  StaticVsMdSettings s;
  s.state = scene.text("state", s.state);
  s.q_max = scene.number("static.q_max", s.q_max);
  s.dq = scene.number("static.dq", s.dq);
  s.inertia = scene.number("md.inertia", s.inertia);
  s.zeta = scene.number("md.zeta", s.zeta);
  s.out = scene.text("out", s.out);
  return s;
}

SceneOutcome run_scene(const std::string& path, const Hooks& hooks) {
  const Scene scene = Scene::read(path);
  SceneOutcome o;
  o.job = scene_job(scene);
  if (o.job == "compress") {
    auto r = run_scene_compress(compress_settings(scene), hooks);
    o.status = r.equilibrium ? 0 : 2;
    o.summary = r.summary;
    o.result = std::move(r);
  } else if (o.job == "triax") {
    auto r = run_triax_study(triax_study_settings(scene), hooks);
    o.status = r.stopped ? 2 : 0;
    o.summary = r.index;
    o.result = std::move(r);
  } else {
    auto r = run_static_vs_md(static_vs_md_settings(scene), hooks);
    o.status = r.reached_q_max() ? 0 : 2;
    o.summary = r.report;
    o.result = std::move(r);
  }
  return o;
}

}  // namespace qg::study
