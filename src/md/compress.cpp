#include "quasigran/md/compress.hpp"

#include "quasigran/io/state_io.hpp"

#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <ostream>
#include <string>
#include <vector>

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

namespace {
// The data rows of a history CSV written by write_history_csv (empty if there is none, or if
// its header is not ours), and the time of its last row.
std::vector<std::string> history_rows(const std::string& path, double& last_time) {
  std::vector<std::string> rows;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line) || line != kHistoryHeader) return rows;
  while (std::getline(in, line))
    if (!line.empty()) rows.push_back(line);
  if (!rows.empty()) last_time = std::stod(rows.back().substr(0, rows.back().find(',')));
  return rows;
}
}  // namespace

void write_history_csv(const std::vector<HistoryRow>& rows, const std::string& path, bool append) {
  double last_time = -std::numeric_limits<double>::infinity();
  const std::vector<std::string> earlier = append ? history_rows(path, last_time) : std::vector<std::string>{};
  write_file_atomic(path, [&](std::ostream& out) {
    out << kHistoryHeader << '\n';
    for (const auto& line : earlier) out << line << '\n';
    for (const auto& r : rows) {
      if (!(r.time > last_time)) continue;  // a resumed run's first row repeats the last one
      out << format_double(r.time) << ',' << format_double(r.solid_fraction) << ','
          << format_double(r.pressure) << ',' << format_double(r.z) << ','
          << format_double(r.kinetic_energy) << '\n';
    }
  });
}

}  // namespace qg::md
