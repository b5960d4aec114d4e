// The scene job `compress` (study/scene_compress.hpp): a random gas, then the `compress` job
// (study::run_compress) on it, and a VTK file of the result.
#include "quasigran/study/scene_compress.hpp"

#include "quasigran/core/types.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/md/gas.hpp"
#include "quasigran/study/md_jobs.hpp"

#include <filesystem>

namespace qg::study {

namespace fs = std::filesystem;

SceneCompressResult run_scene_compress(const SceneCompressSettings& s, const Hooks& hooks) {
  if (s.grains < 2) throw Error("compress: 'grains' must be at least 2");
  const fs::path out(s.out);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out)) throw Error("compress: cannot create directory '" + s.out + "'");
  CompressOptions o;
  o.pressure = s.pressure;
  if (s.mu >= 0) o.mu = s.mu;  // else the gas's own
  if (s.zeta >= 0) o.zeta = s.zeta;
  o.max_steps = s.max_steps;
  o.control_inertia = s.control_inertia;
  o.out = (out / "state.state").string();
  // The `compress` command's files: the state (.unfinished short of equilibrium), its history
  // and summary beside it.
  CompressJobResult job = run_compress(md::random_gas(s.grains, s.solid_fraction, s.seed, s.sizes), o, hooks);
  SceneCompressResult r;
  r.equilibrium = job.md.info.ok();
  r.stopped = job.md.info.status == Status::Stopped;
  r.steps = job.md.info.iterations;
  r.wall_seconds = job.md.info.seconds;
  r.state_file = job.state_file;
  r.summary = std::move(job.summary);
  r.state = std::move(job.state);
  write_state(r.state, (out / "state.vtk").string());
  return r;
}

}  // namespace qg::study
