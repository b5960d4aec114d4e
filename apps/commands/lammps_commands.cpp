// export-lammps and import-lammps: a compress or triax job handed to LAMMPS (MPI), and LAMMPS
// dumps read back as states for the static and network analyses (docs/lammps.md).
#include "commands/command.hpp"
#include "quasigran/analysis/packing.hpp"
#include "quasigran/io/lammps.hpp"
#include "quasigran/io/lammps_job.hpp"
#include "quasigran/io/state_io.hpp"

#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

namespace qg::cli {

namespace {

struct ExportArgs {
  std::string input, job, out;
  LammpsJobSettings o;
  std::vector<double> reverse_at;
  bool ncc = false;
};

// Options that belong to one job only: naming one with the other job is an error.
void check_job_options(CLI::App* cmd, LammpsJobKind kind) {
  const std::vector<std::string> triax_only{"--inertia", "--strain-max", "--record-strain", "--control-bandwidth",
                                            "--settle-steps"};
  const std::vector<std::string> compress_only{"--control-inertia", "--control-gain", "--dt-safety"};
  for (const auto& name : kind == LammpsJobKind::Compress ? triax_only : compress_only) {
    if (cmd->count(name) > 0)
      throw Error(name + " is an option of --job " +
                  (kind == LammpsJobKind::Compress ? "triax" : "compress") + ", not of this job");
  }
}

int run_export(CLI::App* cmd, ExportArgs& a) {
  if (a.job == "compress") a.o.kind = LammpsJobKind::Compress;
  else if (a.job == "triax") a.o.kind = LammpsJobKind::Triax;
  else throw Error("--job: unknown job '" + a.job + "' (known: compress, triax)");
  check_job_options(cmd, a.o.kind);
  if (a.o.kind == LammpsJobKind::Compress && cmd->count("--pressure") == 0)
    a.o.pressure = md::CompressSettings{}.pressure;  // compress's default
  if (!a.reverse_at.empty())
    throw Error("--reverse-at: load reversals are not exported (run the test to the reversal point, import the "
                "final dump and export the unloading from there)");
  if (a.ncc)
    throw Error("--ncc: LAMMPS builds its neighbour lists itself and cannot be held to the initial contacts");
  const State state = read_state(a.input);
  const LammpsJob job = write_lammps_job(state, a.o, a.out);
  for (const auto& note : job.notes) std::fprintf(stderr, "export-lammps: note: %s\n", note.c_str());
  std::fprintf(stderr,
               "export-lammps: wrote %s and %s (%zu grains, P %.6g Pa, dt %.4g s, %ld steps%s)\n"
               "  run: mpirun -np K lmp -in %s\n",
               job.data_file.c_str(), job.script_file.c_str(), state.grains.size(), job.pressure, job.dt, job.steps,
               a.o.kind == LammpsJobKind::Compress ? " at most" : "", job.script_file.c_str());
  return 0;
}

}  // namespace

Command add_export_lammps_command(CLI::App& app) {
  auto a = std::make_shared<ExportArgs>();
  auto* cmd = app.add_subcommand("export-lammps", "write a compress or triax job as a LAMMPS data file + input script");
  cmd->add_option("STATE", a->input, "initial state")->required();
  cmd->add_option("--job", a->job, "compress or triax")->required();
  cmd->add_option("--out", a->out, "directory for packing.data, in.<job>, export.json (and the run's outputs)")
      ->required();
  static_assert(md::CompressSettings{}.pressure == 1e5, "the --pressure help below gives compress's default");
  cmd->add_option("--pressure", a->o.pressure, "compress: target pressure [Pa] (default 1e5); triax: lateral stress "
                                               "(default: the state's)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--mu", a->o.mu, "friction coefficient (default: the state's)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--zeta", a->o.zeta, "normal damping, fraction of critical (default: the state's)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--max-steps", a->o.max_steps, "step budget")->check(CLI::PositiveNumber);
  cmd->add_option("--control-inertia", a->o.control_inertia, "compress: largest controlled strain rate, as an inertia number")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--control-gain", a->o.control_gain, "compress: gain of the stress control")->check(CLI::PositiveNumber);
  cmd->add_option("--dt-safety", a->o.dt_safety, "compress: time step as a fraction of sqrt(m/KN_max)")
      ->check(CLI::Range(1e-4, 0.5));
  cmd->add_flag("--ncc", a->ncc, "(not available in LAMMPS: refused)");
  cmd->add_option("--inertia", a->o.inertia, "triax: inertia number of the axial strain rate")->check(CLI::Range(1e-7, 1.0));
  cmd->add_option("--strain-max", a->o.strain_max, "triax: axial strain where the test ends")->check(CLI::Range(1e-9, 0.5));
  cmd->add_option("--reverse-at", a->reverse_at, "(load reversals: not exported, refused)")->delimiter(',');
  cmd->add_option("--record-strain", a->o.record_strain, "triax: axial strain between CSV rows")->check(CLI::PositiveNumber);
  cmd->add_option("--control-bandwidth", a->o.control_bandwidth, "triax: lateral stress control bandwidth")
      ->check(CLI::Range(1e-3, 10.0));
  cmd->add_option("--settle-steps", a->o.settle_steps,
                  "triax: first bring the LAMMPS packing to equilibrium at P (at most this many steps), since a data "
                  "file carries no tangential forces")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--dump-every", a->o.dump_every, "also dump atoms + contacts every this many steps into OUT/dump")
      ->check(CLI::NonNegativeNumber);
  return {cmd, [a, cmd] { return run_export(cmd, *a); }};
}

Command add_import_lammps_command(CLI::App& app) {
  struct Args {
    std::string dump, contacts, out, like;
    double mu = -1, zeta = -1, young = -1, poisson = -2, density = -1;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("import-lammps", "read a LAMMPS dump (and its contacts) back as a state");
  cmd->add_option("DUMP", a->dump, "atoms dump (dump custom: id x y z radius [mass vx vy vz omegax omegay omegaz])")
      ->required();
  cmd->add_option("--contacts", a->contacts,
                  "local dump of the same step: atom1 atom2 dist ftx fty ftz (as export-lammps writes it); without "
                  "it, contacts come from the overlaps with ft = 0");
  cmd->add_option("--out", a->out, "state to write (.state, .data, .dump, .vtk)")->required();
  cmd->add_option("--like", a->like, "take the material (E, nu, mu, zeta, density) from this state");
  cmd->add_option("--mu", a->mu, "friction coefficient (default 0.3, or --like's)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--zeta", a->zeta, "normal damping (default 0, or --like's)")->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--young", a->young, "Young modulus of the grains [Pa] (default 70e9)")->check(CLI::PositiveNumber);
  cmd->add_option("--poisson", a->poisson, "Poisson ratio (default 0.3)")->check(CLI::Range(-0.999, 0.5));
  cmd->add_option("--density", a->density, "grain density when the dump has no mass column (default 2500)")
      ->check(CLI::PositiveNumber);
  return {cmd, [a] {
            Material m = a->like.empty() ? Material{} : read_state(a->like).material;
            if (a->mu >= 0) m.mu = a->mu;
            if (a->zeta >= 0) m.zeta = a->zeta;
            if (a->young > 0) m.E = a->young;
            if (a->poisson > -1) m.nu = a->poisson;
            if (a->density > 0) m.density = a->density;
            std::ifstream in(a->dump);
            if (!in) throw Error("cannot open dump '" + a->dump + "' (missing file?)");
            LammpsDumpFrame frame = read_lammps_dump(in, a->dump, m);
            if (a->density > 0 && frame.state.material.density != a->density)
              throw Error("--density " + format_double(a->density) + " but the dump's masses give " +
                          format_double(frame.state.material.density));
            std::string how = "contacts from the overlaps (ft = 0)";
            if (!a->contacts.empty()) {
              std::ifstream cin(a->contacts);
              if (!cin) throw Error("cannot open contacts dump '" + a->contacts + "' (missing file?)");
              const LammpsContactImport r = read_lammps_contacts(cin, a->contacts, frame);
              char buf[256];
              std::snprintf(buf, sizeof buf, "%zu contacts from %zu entries (%zu listed twice), %zu sliding, %zu "
                            "brought back onto the Coulomb circle (max excess %.2e)",
                            r.contacts, r.rows, r.duplicates, r.sliding, r.clipped, r.max_excess);
              how = buf;
            }
            validate_state(frame.state);
            write_state(frame.state, a->out);
            const double P = contact_stress(frame.state).trace() / 3;
            std::fprintf(stderr, "import-lammps: step %lld, %zu grains, %s; P %.6g Pa; wrote %s\n",
                         static_cast<long long>(frame.timestep), frame.state.grains.size(), how.c_str(), P,
                         a->out.c_str());
            return 0;
          }};
}

}  // namespace qg::cli
