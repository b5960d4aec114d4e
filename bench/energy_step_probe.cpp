// Diagnosis of the static path's Ipopt energy step (statics/energy_step.hpp) on one state:
//   energy_step_probe STATE E1 [PRINT_LEVEL [PROXIMAL_WEIGHT]]
// applies the axial strain E1 to STATE (in equilibrium) and minimizes the network's incremental
// energy, printing Ipopt's iterations (PRINT_LEVEL, default 5), the outcome and the minimizer's
// residuals by the independent checks.
#include "quasigran/analysis/packing.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/statics/energy_step.hpp"

#include <cstdio>
#include <cstdlib>

int main(int argc, char** argv) {
  using namespace qg;
  using namespace qg::statics;
  if (argc < 3) {
    std::fprintf(stderr, "usage: energy_step_probe STATE E1 [PRINT_LEVEL [PROXIMAL_WEIGHT]]\n");
    return 2;
  }
  try {
    const State s = read_state(argv[1]);
    NetworkSettings ns;
    ns.strains = StrainDofs::Diagonal;
    ns.all_sticking = false;
    const Network net = extract_network(s, ns);
    std::vector<Vec3> ft, n;
    std::vector<double> kt;
    for (const NetworkContact& c : net.contacts) {
      ft.push_back(c.ft);
      n.push_back(c.n);
      kt.push_back(c.kt);
    }
    const double P = contact_stress(s).trace() / 3;
    EnergyStepSettings set;
    set.print_level = argc > 3 ? std::atoi(argv[3]) : 5;
    if (argc > 4) set.proximal_weight = std::atof(argv[4]);
    const EnergyStepResult r = minimize_increment(s, net, ft, n, kt, std::atof(argv[2]), P, net.mean_diameter, set);
    const Residuals res = residuals(r.state, P);
    const Mat3 sigma = contact_stress(r.state);
    std::printf("%s: %s; %ld Ipopt iterations, %d Tresca problems, threshold change %.3g, energy drop %.6g, "
                "%.2f s\nmax force %.3g a^2 P, torque %.3g a^3 P, sigma/P %.9f %.9f %.9f\n",
                to_string(r.info.status), r.info.message.c_str(), static_cast<long>(r.info.iterations),
                r.threshold_updates, r.threshold_change, r.energy_drop, r.info.seconds, res.max_force,
                res.max_torque, sigma(0, 0) / P, sigma(1, 1) / P, sigma(2, 2) / P);
    return r.info.ok() ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "energy_step_probe: %s\n", e.what());
    return 2;
  }
}
