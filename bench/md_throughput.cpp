// MD throughput: particle-steps per second on a dense frictional packing at 100 kPa, on 1 and 2
// threads. The packing is made reproducibly (gas, seed 1, compressed with mu = 0.3 to
// equilibrium) and cached; --export-lammps writes the same run for LAMMPS (bench/lammps/).
//
//   build/bin/md_throughput [--grains 4000] [--steps 3000] [--cache FILE] [--export-lammps DIR]
//                           [--only-threads T]
//
// The JSON line also carries a checksum of the final positions, velocities and spins of each run
// (FNV-1a over their bytes), so that a change to the engine can be checked to give bitwise the
// same trajectory, and the 1- and 2-thread runs to agree bitwise. --only-threads T times only a
// T-thread run (for quick A/B comparisons; the JSON line then has no speed-up), with the work
// split the threads ended with (pair_shares) and each thread's seconds in the step's phases
// (drift, pair forces, gather, waiting for the other threads, serial part between steps: where a
// 2-thread step loses time), each thread's plan at the end (StepScheduler::plan_summary: pair blocks,
// those reading only its own grains, grain blocks, those with only its pairs, the other
// threads' grains it reads, its leading sums) and the plan placements of the timed run.
#include "quasigran/analysis/packing.hpp"
#include "quasigran/io/lammps.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/md/compress.hpp"
#include "quasigran/md/gas.hpp"

#include <omp.h>

#include <chrono>
#include <ctime>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

using namespace qg;

namespace {

State make_packing(std::size_t n, const std::string& cache) {
  if (std::filesystem::exists(cache)) return read_state(cache);
  std::fprintf(stderr, "preparing %zu grains at 100 kPa (cached in %s)\n", n, cache.c_str());
  State s = md::random_gas(n, 0.3, 1, 1e-3);
  s.material.mu = 0.3;
  s.material.zeta = 0.7;
  md::Settings set;
  set.control_inertia = 1e-2;
  // A fixed budget, so that the packing is the same on every machine: 120 000 steps bring it to
  // 100 kPa within 1e-4 (full SPEC §3 equilibrium takes several times longer and does not
  // matter for a throughput measurement).
  md::RunSettings run;
  run.max_steps = 120'000;
  run.on_progress = [](const md::Progress& p) { std::fprintf(stderr, "%s\n", md::format_progress(p).c_str()); };
  md::compress_isotropic(s, 100e3, set, run);
  const double P = (contact_stress(s) + kinetic_stress(s)).trace() / 3;
  if (std::abs(P - 100e3) > 1e-3 * 100e3) throw Error("bench: the packing did not reach 100 kPa");
  write_state(s, cache);
  return s;
}

// Small random velocities (same seed every time), so that contacts do evolve during the run.
// Tangential forces start from zero, as they must in LAMMPS (a data file carries no contact
// history): both codes then run the same trajectory, and their pressures can be compared.
void agitate(State& s) {
  for (auto& c : s.contacts) {
    c.ft.setZero();
    c.sliding = false;
  }
  std::mt19937_64 rng(42);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double m = sphere_mass(s.grains.r[0], s.material.density);
  const double v = std::sqrt(1e-6 * 100e3 * 1e-9 / m);  // kinetic energy ~ 1e-6 P a^3 per grain
  for (auto& vk : s.grains.v) vk = v * Vec3(normal(rng), normal(rng), normal(rng));
  for (auto& a : s.control.axis) a = {AxisMode::StrainRate, 0.0};
}

double g_final_pressure = 0;
std::string g_shares;  // the pair loop's work split at the end of the run (Engine::pair_split)
std::string g_phases;  // per thread: seconds in drift, pairs, gather, barriers (StepScheduler::thread_times)
double g_cpu_seconds = 0;
double g_wall_seconds = 0;  // process CPU time of the timed steps (all threads)

double cpu_now() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}
std::uint64_t g_checksum = 0;
long g_rebuilds = 0;
std::string g_plans;  // each thread's plan at the end
long g_placements = 0;  // plan placements during the timed run
double g_placement_us = 0;  // each, on average

std::uint64_t checksum(const Grains& g) {
  std::uint64_t h = 1469598103934665603ull;
  const auto add = [&](const std::vector<Vec3>& v) {
    for (const Vec3& x : v)
      for (int a = 0; a < 3; ++a) {
        std::uint64_t bits;
        std::memcpy(&bits, &x[a], sizeof bits);
        for (int b = 0; b < 8; ++b) h = (h ^ ((bits >> (8 * b)) & 0xff)) * 1099511628211ull;
      }
  };
  add(g.x);
  add(g.v);
  add(g.w);
  return h;
}

double throughput(const State& start, int threads, long steps, double dt) {
  omp_set_num_threads(threads);
  State s = start;
  md::Settings set;
  set.dt = dt;
  md::Engine e(s, set);
  e.run(100);  // warm-up
  const md::StepScheduler& sched = e.scheduler();
  const std::vector<md::StepScheduler::ThreadTimes> times_before = sched.thread_times();
  const long rebuilds_before = e.rebuilds(), placements_before = sched.placements();
  const double placement_seconds_before = sched.placement_seconds();
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = cpu_now();
  e.run(steps);
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  g_cpu_seconds = cpu_now() - c0;
  g_wall_seconds = sec;
  g_final_pressure = e.stress().trace() / 3;
  g_checksum = checksum(s.grains);
  g_rebuilds = e.rebuilds() - rebuilds_before;
  g_phases.clear();
  for (std::size_t k = 0; k < sched.thread_times().size(); ++k) {
    const auto& t = sched.thread_times()[k];
    const auto b = k < times_before.size() ? times_before[k] : md::StepScheduler::ThreadTimes{};
    char buf[200];
    std::snprintf(buf, sizeof buf, "%s[%.4f, %.4f, %.4f, %.4f, %.4f]", g_phases.empty() ? "" : ", ", t.drift - b.drift,
                  t.pairs - b.pairs, t.gather - b.gather, t.waiting - b.waiting, t.serial - b.serial);
    g_phases += buf;
  }
  g_plans.clear();
  for (const auto& p : sched.plan_summary()) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "%s[%zu, %zu, %zu, %zu, %zu, %zu]", g_plans.empty() ? "" : ", ", p.pair_blocks,
                  p.own_pair_blocks, p.grain_blocks, p.own_grain_blocks, p.foreign_grains, p.leads);
    g_plans += buf;
  }
  g_placements = sched.placements() - placements_before;
  g_placement_us = g_placements > 0 ? (sched.placement_seconds() - placement_seconds_before) / static_cast<double>(g_placements) * 1e6 : 0.0;
  g_shares.clear();
  for (double share : sched.split().shares())
    g_shares += (g_shares.empty() ? "" : ", ") + std::to_string(share).substr(0, 5);
  return static_cast<double>(steps) * static_cast<double>(s.grains.size()) / sec;
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t n = 4000;
  long steps = 3000;
  std::string cache, lammps_dir;
  int only_threads = 0;
  for (int k = 1; k < argc; ++k) {
    const std::string arg = argv[k];
    const auto next = [&] {
      if (k + 1 >= argc) throw Error("missing value after " + arg);
      return std::string(argv[++k]);
    };
    if (arg == "--grains") n = std::stoul(next());
    else if (arg == "--steps") steps = std::stol(next());
    else if (arg == "--cache") cache = next();
    else if (arg == "--export-lammps") lammps_dir = next();
    else if (arg == "--only-threads") only_threads = std::stoi(next());
    else {
      std::fprintf(stderr, "md_throughput: unknown option '%s'\n", arg.c_str());
      return 1;
    }
  }
  try {
    if (cache.empty()) cache = "bench-packing-" + std::to_string(n) + ".state";
    State s = make_packing(n, cache);
    agitate(s);
    // The step the engine would choose for this packing (stress scale 100 kPa).
    State probe = s;
    for (auto& a : probe.control.axis) a = {AxisMode::Stress, 100e3};
    const double dt = md::Engine(probe).dt();
    if (!lammps_dir.empty()) {
      std::filesystem::create_directories(lammps_dir);
      write_file_atomic(lammps_dir + "/packing.data", [&](std::ostream& o) { write_lammps_data(s, o); });
      write_file_atomic(lammps_dir + "/params.txt", [&](std::ostream& o) {
        o << "dt " << format_double(dt) << "\nsteps " << steps << "\nE " << s.material.E << "\nnu "
          << s.material.nu << "\nmu " << s.material.mu << "\nzeta " << s.material.zeta << "\n";
      });
    }
    if (only_threads > 0) {
      const double rate = throughput(s, only_threads, steps, dt);
      // per CPU second: on a busy machine a 1-thread run's CPU time is steadier than its wall time
      std::printf("{\"grains\": %zu, \"steps\": %ld, \"threads\": %d, \"particle_steps_per_s\": %.4g, "
                  "\"particle_steps_per_cpu_s\": %.4g, \"pressure_after_run\": %.17g, \"checksum\": \"%016llx\", "
                  "\"pair_shares\": [%s], \"list_rebuilds\": %ld, \"wall_s\": %.4f, \"thread_seconds_drift_pairs_gather_waiting_serial\": [%s], "
                  "\"thread_plans_pairblocks_own_grainblocks_own_foreigngrains_leads\": [%s], \"placements\": %ld, "
                  "\"placement_us_each\": %.1f}\n",
                  s.grains.size(), steps, only_threads, rate,
                  static_cast<double>(steps) * static_cast<double>(s.grains.size()) / g_cpu_seconds, g_final_pressure,
                  static_cast<unsigned long long>(g_checksum), g_shares.c_str(), g_rebuilds, g_wall_seconds, g_phases.c_str(),
                  g_plans.c_str(), g_placements, g_placement_us);
      return 0;
    }
    const double one = throughput(s, 1, steps, dt);
    const std::uint64_t sum_one = g_checksum;
    const double two = throughput(s, 2, steps, dt);
    std::printf("{\"grains\": %zu, \"steps\": %ld, \"dt\": %.6g, \"particle_steps_per_s_1thread\": %.4g, "
                "\"particle_steps_per_s_2threads\": %.4g, \"speedup\": %.3f, \"pressure_after_run\": %.8g, "
                "\"checksum\": \"%016llx\", \"bitwise_1_2_threads\": %s}\n",
                s.grains.size(), steps, dt, one, two, two / one, g_final_pressure,
                static_cast<unsigned long long>(sum_one), sum_one == g_checksum ? "true" : "false");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "md_throughput: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
