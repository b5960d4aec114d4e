// Where the CPU time of a static path goes (issue 15): runs `quasigran static STATE --q-max Q
// --dq D` in-process and prints one JSON object with the path's cost breakdown (PathResult's
// timers and counts: setup, assembly, factorizations, GMRES with its preconditioner solves,
// residual evaluations, verification, Newton and continuation iterations) and one line per
// increment (iterations, halvings, GMRES iterations, factorizations, sliding contacts).
// Usage: static_profile STATE Q_MAX DQ [adaptive=0|1] [amg=0|1] [substeps=M] [damping=D] [takeover=H]
// (adaptive=1: PathSettings::adaptive_forcing on; amg=1: PathSettings::preconditioner Amg, amg=0 Cholmod, else Auto;
// substeps, damping, takeover: law_substeps, continuation_damping, takeover_after_halvings; run with OMP_NUM_THREADS=1)
#include "quasigran/io/state_io.hpp"
#include "quasigran/statics/incremental.hpp"

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <string>

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: static_profile STATE Q_MAX DQ [adaptive=0|1] [amg=0|1] [substeps=M] [damping=D] [takeover=H]\n");
    return 1;
  }
  try {
    const qg::State s = qg::read_state(argv[1]);
    qg::statics::PathSettings set;
    set.q_max = std::atof(argv[2]);
    set.dq = std::atof(argv[3]);
    for (int k = 4; k < argc; ++k) {
      const std::string a = argv[k];
      const auto eq = a.find('=');
      const std::string key = a.substr(0, eq), value = eq == std::string::npos ? "" : a.substr(eq + 1);
      if (key == "adaptive") set.adaptive_forcing = std::atoi(value.c_str()) != 0;
      else if (key == "amg") set.preconditioner = std::atoi(value.c_str()) != 0 ? qg::statics::Preconditioner::Amg : qg::statics::Preconditioner::Cholmod;
      else if (key == "substeps") set.law_substeps = std::atoi(value.c_str());
      else if (key == "damping") set.continuation_damping = std::atof(value.c_str());
      else if (key == "takeover") set.takeover_after_halvings = std::atoi(value.c_str());
      else throw std::runtime_error("unknown setting " + a);
    }
    const qg::statics::PathResult r = qg::statics::StaticPath(set).run(s);
    int halvings = 0;
    for (const auto& x : r.records) halvings += x.halvings;
    std::printf("{\"end\": \"%s\", \"increments\": %zu, \"cpu_seconds\": %.3f, \"seconds\": %.3f,\n", to_string(r.end),
                r.records.size() - 1, r.cpu_seconds, r.seconds);
    std::printf(" \"setup_seconds\": %.3f, \"assembly_seconds\": %.3f, \"factor_seconds\": %.3f, "
                "\"gmres_seconds\": %.3f, \"precondition_seconds\": %.3f, \"evaluate_seconds\": %.3f, "
                "\"verify_seconds\": %.3f,\n",
                r.setup_seconds, r.assembly_seconds, r.factor_seconds, r.gmres_seconds, r.precondition_seconds,
                r.evaluate_seconds, r.verify_seconds);
    std::printf(" \"factorizations\": %d, \"gmres_iterations\": %d, \"newton_iterations\": %d, "
                "\"continuation_iterations\": %d, \"evaluations\": %d, \"lu_solves\": %d, \"halvings\": %d,\n",
                r.factorizations, r.gmres_iterations, r.newton_iterations, r.continuation_iterations, r.evaluations,
                r.lu_solves, halvings);
    std::printf(" \"relaxations\": %d, \"relax_md_steps\": %ld, \"relax_seconds\": %.3f, \"renetworks\": %d, "
                "\"q_over_P_peak\": %.6g,\n",
                r.relaxations, r.relax_md_steps, r.relax_seconds, r.renetworks, r.q_peak);
    std::printf(" \"eps_a_end\": %.10g, \"q_over_P_end\": %.6g,\n \"rows\": [\n", r.records.back().eps_a, r.q_end);
    for (std::size_t i = 1; i < r.records.size(); ++i) {
      const auto& x = r.records[i];
      std::printf("  {\"q\": %.4f, \"eps_a\": %.8g, \"it\": %d, \"halv\": %d, \"gmres\": %d, \"fact\": %d, "
                  "\"sliding\": %d, \"open\": %d}%s\n",
                  x.q_over_P, x.eps_a, x.iterations, x.halvings, x.gmres_iterations, x.factorizations, x.n_sliding,
                  x.n_open, i + 1 < r.records.size() ? "," : "");
    }
    std::printf(" ]}\n");
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "static_profile: %s\n", e.what());
    return 1;
  }
}
