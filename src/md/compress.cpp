#include "quasigran/md/compress.hpp"

#include "quasigran/io/state_io.hpp"

#include <chrono>
#include <cmath>
#include <ostream>

namespace qg::md {

CompressResult compress_isotropic(State& state, double pressure, const Settings& settings,
                                  const RunSettings& options) {
  if (!(pressure > 0)) throw Error("compress: the pressure must be positive");
  state.control = Control::isotropic(pressure);
  Engine engine(state, settings);
  CompressResult out;
  const auto start = std::chrono::steady_clock::now();
  const long first = engine.steps();
  const double n = static_cast<double>(state.grains.size());
  RunSettings run = options;
  run.on_check = [&](const Progress& p) {
    out.history.push_back({p.time, p.solid_fraction, p.pressure,
                           2.0 * static_cast<double>(p.contacts) / n, engine.kinetic_energy()});
    if (std::abs(p.pressure - pressure) < 1e-2 * pressure && engine.control_inertia() > kSettleInertia)
      engine.set_control_inertia(kSettleInertia);
    if (options.on_check) options.on_check(p);
  };
  const RunResult r = run_to_equilibrium(engine, run);
  engine.write_back();
  out.info = r.info;
  out.last = r.last;
  out.info.iterations = engine.steps() - first;
  out.info.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

void write_history_csv(const std::vector<HistoryRow>& rows, const std::string& path) {
  write_file_atomic(path, [&](std::ostream& out) {
    out << "time,solid_fraction,pressure,z,kinetic_energy\n";
    for (const auto& r : rows)
      out << format_double(r.time) << ',' << format_double(r.solid_fraction) << ','
          << format_double(r.pressure) << ',' << format_double(r.z) << ','
          << format_double(r.kinetic_energy) << '\n';
  });
}

}  // namespace qg::md
