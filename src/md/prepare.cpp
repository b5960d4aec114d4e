#include "quasigran/md/prepare.hpp"

#include "quasigran/analysis/packing.hpp"
#include "quasigran/core/size_distribution.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/md/gas.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>

namespace qg::md {

namespace fs = std::filesystem;

std::string state_file_name(char protocol, std::uint64_t seed, double pressure) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%c-%llu-%g.state", protocol, static_cast<unsigned long long>(seed), pressure);
  return buf;
}

double mix_elastic_gas(State& state, double target, std::uint64_t seed) {
  const Material kept = state.material;
  state.material.mu = 0;
  state.material.zeta = 0;
  for (auto& a : state.control.axis) a = {AxisMode::StrainRate, 0.0};
  state.contacts.clear();
  // Velocities: Maxwell distribution with rms speed v; step sized for the Hertz collision at 4 v
  // (the fast tail), 1/50 of sqrt(m_red / KN(h_max)). The shortest collision is that of two of
  // the smallest grains (its duration scales as (m_red^2 / R*)^(1/5), i.e. as the diameter), so
  // unequal spheres take the smallest diameter; equal ones the mean, as always.
  const SizeSummary sizes = size_summary(state);
  const double d = sizes.d_min < sizes.d_max ? sizes.d_min : mean_diameter(state);
  const double m = sphere_mass(d / 2, state.material.density), m_red = m / 2;
  const auto law = HertzMindlin::from(state.material);
  const double v = 1e-3 * std::sqrt(law.normal.e_star / state.material.density);  // h_max/a ~ 1e-3
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
  std::normal_distribution<double> normal(0.0, v / std::sqrt(3.0));
  Vec3 mean = Vec3::Zero();
  for (auto& vk : state.grains.v) {
    vk = Vec3(normal(rng), normal(rng), normal(rng));
    mean += vk;
  }
  mean /= static_cast<double>(state.grains.size());
  for (auto& vk : state.grains.v) vk -= mean;  // no drift of the whole packing
  for (auto& wk : state.grains.w) wk.setZero();
  const double v_fast = 4 * v;
  const double h_max =
      std::pow(15 * m_red * v_fast * v_fast / (16 * law.normal.e_star * std::sqrt(d / 4)), 0.4);
  Settings set;
  set.dt = 0.02 * std::sqrt(m_red / law.normal.stiffness(h_max, d / 4));
  Engine engine(state, set);
  const double n = static_cast<double>(state.grains.size());
  const long initial = engine.contacts_created();
  double per_grain = 0;
  while (per_grain < target) {
    engine.run(100);
    per_grain = 2.0 * static_cast<double>(engine.contacts_created() - initial) / n;
  }
  // Stop the gas: the compression that follows starts from rest, without contacts.
  for (auto& vk : state.grains.v) vk.setZero();
  for (auto& wk : state.grains.w) wk.setZero();
  state.contacts.clear();
  state.material = kept;
  return per_grain;
}

namespace {

// Where a stage whose budget ran out keeps its state: P-S-PRESSURE.unfinished.state beside
// `path` (P-S-PRESSURE.state); the next run resumes from it.
std::string unfinished_path(const std::string& path) {
  const fs::path p(path);
  return (p.parent_path() / (p.stem().string() + ".unfinished.state")).string();
}

// Compresses `state` to `pressure` with `mu` during the stage; the written state carries the
// options' material (mu = 0.3) whatever the stage used. A resumed stage adds its rows to the
// history the cut run wrote.
PreparedState run_stage(State& state, double pressure, double mu, const PrepareSettings& o,
                        const std::string& path, bool resumed) {
  PreparedState out;
  out.pressure = pressure;
  state.material.mu = mu;
  state.material.zeta = o.assembly_zeta;
  RunSettings run;
  run.max_steps = o.max_steps;
  run.stop_requested = o.stop_requested;
  run.progress_seconds = o.progress_seconds;
  run.on_progress = o.on_progress;
  const CompressResult r = compress_isotropic(state, pressure, o.md, run);
  state.material = o.material;  // what every state carries (SPEC §4)
  state.cell.L0 = state.cell.L;  // strains of later tests count from this state
  out.equilibrium = r.info.ok();
  out.info = r.info;
  const fs::path p(path);
  out.file = out.equilibrium ? path : unfinished_path(path);
  write_state(state, out.file);
  write_history_csv(r.history, (p.parent_path() / (p.stem().string() + ".history.csv")).string(), resumed);
  if (out.equilibrium && fs::exists(unfinished_path(path))) fs::remove(unfinished_path(path));
  out.stats = describe(state);
  return out;
}

// A state found on disk continues this run only if its grains were drawn from the options'
// distribution (same names are used for every distribution).
void check_sizes(const State& state, const PrepareSettings& o, const std::string& path) {
  const bool equal = o.sizes.kind == SizeDistribution::Kind::Monodisperse;
  const std::string wanted = equal ? std::string() : o.sizes.to_string();
  if (state.size_distribution != wanted)
    throw Error("prepare: " + path + " holds grains of size distribution '" +
                (state.size_distribution.empty() ? "monodisperse" : state.size_distribution) +
                "', not the requested '" + o.sizes.to_string() + "': use another --out directory");
}

}  // namespace

std::string format_prepare_stage(const PrepareStage& s) {
  char line[256];
  const auto seed = static_cast<unsigned long long>(s.seed);
  switch (s.kind) {
    case PrepareStage::Kind::Gas:
      std::snprintf(line, sizeof line, "prepare %c seed %llu: random gas of %zu grains", s.protocol, seed, s.grains);
      break;
    case PrepareStage::Kind::Mixed:
      std::snprintf(line, sizeof line, "prepare %c seed %llu: mixed, %.1f collisions per grain", s.protocol, seed,
                    s.collisions_per_grain);
      break;
    case PrepareStage::Kind::Compressing:
      std::snprintf(line, sizeof line, "prepare %c seed %llu: compressing to %g Pa (mu = %g)%s", s.protocol, seed,
                    s.pressure, s.mu, s.resumed ? ", resumed" : "");
      break;
  }
  return line;
}

namespace {
// A stage report for PrepareSettings::on_stage: what every stage says (protocol, seed, grains).
PrepareStage stage_of(const PrepareSettings& o, PrepareStage::Kind kind) {
  PrepareStage st;
  st.kind = kind;
  st.protocol = o.protocol;
  st.seed = o.seed;
  st.grains = o.grains;
  return st;
}
}  // namespace

std::vector<PreparedState> prepare(const PrepareSettings& o) {
  if (o.protocol != 'A' && o.protocol != 'C')
    throw Error(std::string("prepare: unknown protocol '") + o.protocol + "' (known: A, C)");
  if (o.grains < 2) throw Error("prepare: need at least 2 grains");
  if (o.pressures.empty()) throw Error("prepare: no pressures given");
  for (std::size_t k = 0; k < o.pressures.size(); ++k) {
    if (!(o.pressures[k] > 0)) throw Error("prepare: pressures must be positive");
    if (k && !(o.pressures[k] > o.pressures[k - 1])) throw Error("prepare: pressures must increase");
  }
  fs::create_directories(o.out_dir);
  const auto path_of = [&](double P) { return (fs::path(o.out_dir) / state_file_name(o.protocol, o.seed, P)).string(); };
  const auto unfinished_of = [&](double P) { return unfinished_path(path_of(P)); };

  std::vector<PreparedState> done;
  State state;
  for (std::size_t k = 0; k < o.pressures.size(); ++k) {
    const double P = o.pressures[k];
    const std::string path = path_of(P);
    if (fs::exists(path)) {  // an earlier run finished this stage
      state = read_state(path);
      check_sizes(state, o, path);
      PreparedState r;
      r.pressure = P;
      r.file = path;
      r.equilibrium = r.reused = true;
      r.info = {Status::Success, "reused " + path};
      r.stats = describe(state);
      done.push_back(r);
      continue;
    }
    const bool resume = fs::exists(unfinished_of(P));
    if (resume) {
      state = read_state(unfinished_of(P));
      check_sizes(state, o, unfinished_of(P));
    } else if (k == 0) {
      if (o.protocol == 'A') {
        if (o.on_stage) o.on_stage(stage_of(o, PrepareStage::Kind::Gas));
        state = random_gas(o.grains, o.gas_solid_fraction, o.seed, o.sizes, o.material);
      } else {
        // C starts from A's state at the first pressure (made, or read back, on the way).
        PrepareSettings a = o;
        a.protocol = 'A';
        a.pressures = {P};
        const auto base = prepare(a);
        if (!base.back().equilibrium) return done;
        state = read_state(base.back().file);
        state.cell.L *= o.mixing_dilation;
        for (auto& x : state.grains.x) x *= o.mixing_dilation;
        state.cell.L0 = state.cell.L;
        const double reached = mix_elastic_gas(state, o.collisions_per_grain, o.seed);
        if (o.on_stage) {
          PrepareStage st = stage_of(o, PrepareStage::Kind::Mixed);
          st.collisions_per_grain = reached;
          o.on_stage(st);
        }
      }
    }
    // Stage friction: A assembles without friction; C, and every further pressure, with mu.
    const double mu = (k == 0 && o.protocol == 'A') ? 0.0 : o.material.mu;
    if (o.on_stage) {
      PrepareStage st = stage_of(o, PrepareStage::Kind::Compressing);
      st.pressure = P;
      st.mu = mu;
      st.resumed = resume;
      o.on_stage(st);
    }
    PreparedState r = run_stage(state, P, mu, o, path, resume);
    done.push_back(r);
    if (!r.equilibrium) break;
  }
  return done;
}

}  // namespace qg::md
