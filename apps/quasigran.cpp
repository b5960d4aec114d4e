// quasigran: the one command-line entry point. Each subcommand lives in apps/commands/ and
// registers itself here; errors are reported as "quasigran: error: ..." with exit status 1.
#include "commands/command.hpp"

#include <csignal>
#include <cstdio>
#include <exception>
#include <vector>

namespace qg::cli {
std::atomic<bool> g_stop{false};  // lock-free, so a signal handler may store to it
}
extern "C" void on_signal(int) { qg::cli::g_stop = true; }

int main(int argc, char** argv) {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  CLI::App app{"Quasigran: quasistatic deformation of granular packings (MD and static solver)"};
  app.require_subcommand(1);
  using namespace qg::cli;
  const std::vector<Command> commands{
      add_info_command(app),    add_gas_command(app),     add_compress_command(app),
      add_convert_command(app), add_prepare_command(app), add_run_command(app),
      add_triax_command(app),   add_moduli_command(app),  add_static_command(app),
      add_indeterminacy_command(app), add_capacity_command(app),
      add_export_lammps_command(app), add_import_lammps_command(app),
  };
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    for (const auto& c : commands)
      if (*c.app) return c.run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "quasigran: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
