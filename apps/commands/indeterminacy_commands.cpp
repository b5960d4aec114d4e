// indeterminacy and capacity: force indeterminacy of a state's contact network (SPEC §6) and the
// largest deviator it carries with rigid grains.
#include "commands/command.hpp"
#include "commands/progress.hpp"
#include "quasigran/analysis/packing.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/statics/capacity.hpp"
#include "quasigran/statics/indeterminacy.hpp"

#include <cstdio>
#include <iostream>
#include <map>
#include <memory>

namespace qg::cli {

using nlohmann::json;
using namespace qg::statics;

namespace {

const std::map<std::string, StrainDofs> kStressRows{
    {"none", StrainDofs::None}, {"diagonal", StrainDofs::Diagonal}, {"full", StrainDofs::Full}};

struct IndeterminacyArgs {
  std::vector<std::string> states, statuses;
  std::string stress_rows = "diagonal";
  std::string csv, mobilization_out;
  double tol = -1;
  int bins = 20;
  bool as_json = false, all_sticking = false, no_distance = false, all_contacts = false;
  double block_tol = 1e-10;
};

// One progress line of `indeterminacy` (StderrProgress adds the prefix and the elapsed time).
std::string indeterminacy_progress(const Progress& p) {
  char buf[160];
  const std::string stage = p.stage;
  if (stage == "rank")
    std::snprintf(buf, sizeof buf, p.done ? "rank %.0f found" : "rank of the equilibrium matrix (SuiteSparseQR)", p.value);
  else if (stage == "boundary distance: contacts")
    std::snprintf(buf, sizeof buf, "boundary distance: %ld contacts evaluated (of at most %ld), smallest r_c %.4g N",
                  p.done, p.total, p.value);
  else
    std::snprintf(buf, sizeof buf, "%s", p.stage);
  return buf;
}

json analyse(const std::string& path, const std::string& statuses, const IndeterminacyArgs& a,
             const ProgressCallback& progress) {
  const State s = read_state(path);
  NetworkSettings ns;
  ns.strains = kStressRows.at(a.stress_rows);
  ns.all_sticking = a.all_sticking || !statuses.empty();
  Network net = extract_network(s, ns);
  std::vector<Vec3> slip;
  if (!statuses.empty()) slip = apply_statuses(net, s.contacts.size(), read_statuses(statuses));
  IndeterminacySettings is;
  is.rank_tolerance = a.tol;
  is.progress = progress;
  ForceIndeterminacy fi(is);
  fi.compute(net, slip);
  if (!fi.info().ok()) throw Error(path + ": " + fi.info().message);
  const Coordination z = coordination(s);
  json j = to_json(fi.counts());
  j["state"] = path;
  j["statuses"] = statuses.empty() ? (a.all_sticking ? "all sticking" : "state") : statuses;
  j["stress_rows"] = a.stress_rows;
  j["grains"] = s.grains.size();
  j["z_star"] = z.z_star;
  j["mu"] = s.material.mu;
  j["mobilization"] = to_json(mobilization(net, a.bins));
  if (!a.no_distance) {
    BoundaryDistanceSettings bs;
    bs.rank_tolerance = a.tol;
    bs.block_tolerance = a.block_tol;
    bs.all_contacts = a.all_contacts;
    bs.progress = progress;
    AdmissibleBoundaryDistance bd(bs);
    bd.compute(net, slip);
    if (!bd.info().ok()) throw Error(path + ": boundary distance: " + bd.info().message);
    json b = to_json(bd.result());
    const auto& r = bd.result();
    if (r.argmin >= 0) {
      const int nc = r.contacts[r.argmin].contact;
      b["argmin"]["state_contact"] = net.contacts[nc].state_index;
      b["argmin"]["status"] = to_string(net.contacts[nc].status);
      b["argmin"]["mobilization"] = net.contacts[nc].ft.norm() / (s.material.mu * net.contacts[nc].fn);
      // The minimizing self-stress: its largest contact change and how many contacts it spreads over.
      const Eigen::VectorXd d = bd.minimizing_self_stress(r.argmin);
      double sum2 = 0, sum4 = 0, dmax = 0;
      for (const auto& c : net.contacts) {
        if (c.status == ContactStatus::Open) continue;
        const double x = d.segment(c.row, c.rows()).squaredNorm();
        sum2 += x;
        sum4 += x * x;
        dmax = std::max(dmax, std::sqrt(x));
      }
      b["argmin"]["self_stress_max_contact_change_over_mean_fn"] = dmax / r.mean_fn;
      b["argmin"]["self_stress_participation"] = sum4 > 0 ? sum2 * sum2 / sum4 : 0.0;
    }
    if (b.contains("cone_argmin")) b["cone_argmin"]["state_contact"] = net.contacts[r.cone_contact].state_index;
    j["boundary_distance"] = b;
  }
  return j;
}

void print_text(const json& j) {
  const auto& c = j["contacts"];
  std::printf("%s (statuses: %s, stress rows: %s)\n", j["state"].get<std::string>().c_str(),
              j["statuses"].get<std::string>().c_str(), j["stress_rows"].get<std::string>().c_str());
  std::printf("  active grains N*   %d of %zu  (z* %.4f)\n", j["active_grains"].get<int>(),
              j["grains"].get<std::size_t>(), j["z_star"].get<double>());
  std::printf("  contacts           sticking %d  sliding %d  frictionless %d  open %d\n", c["sticking"].get<int>(),
              c["sliding"].get<int>(), c["frictionless"].get<int>(), c["open"].get<int>());
  std::printf("  unknowns %d  equations (dofs) %d  rank %d  (SuiteSparseQR tol %.3g, %.3f s)\n",
              j["unknowns"].get<int>(), j["dofs"].get<int>(), j["rank"].get<int>(), j["rank_tolerance"].get<double>(),
              j["seconds"].get<double>());
  std::printf("  h %d  (h/N* %.4f, h/DOF %.4f)   k %d = %d trivial (3 translations, %d free spins) + %d\n",
              j["h"].get<int>(), j["h_per_grain"].get<double>(), j["h_per_dof"].get<double>(), j["k"].get<int>(),
              j["trivial_mechanisms"]["translations"].get<int>() + j["trivial_mechanisms"]["free_spins"].get<int>(),
              j["trivial_mechanisms"]["free_spins"].get<int>(), j["nontrivial_mechanisms"].get<int>());
  const auto& m = j["mobilization"];
  if (m["contacts"].get<std::size_t>())
    std::printf("  mobilization |FT|/(mu FN): mean %.4f  max %.4f  at limit %.2f%%  min cone distance %.3g <FN>\n",
                m["mean"].get<double>(), m["max"].get<double>(), 100 * m["fraction_at_limit"].get<double>(),
                m["cone_distance_over_mean_fn"]["min"].get<double>());
  if (j.contains("boundary_distance")) {
    const auto& b = j["boundary_distance"];
    auto str = [](const json& v) {
      char buf[64];
      if (v.is_string()) return v.get<std::string>();
      std::snprintf(buf, sizeof buf, "%.4g", v.get<double>());
      return std::string(buf);
    };
    std::printf("  distance to the admissible boundary: %s <FN> (%s a^2 P); per-contact cone distance %s <FN>;"
                " %d of %zu evaluated contacts (of %d) determined (P_cc = 0)  (%.2f s QR + %.2f s blocks)\n",
                str(b["distance_over_mean_fn"]).c_str(), str(b["distance_over_a2P"]).c_str(),
                str(b["cone_distance_over_mean_fn"]).c_str(), b["determined_contacts"].get<int>(),
                b["evaluated_contacts"].get<std::size_t>(), b["contacts"].get<int>(), b["seconds_qr"].get<double>(), b["seconds_blocks"].get<double>());
    if (b.contains("argmin"))
      std::printf("    at contact %d (%s, mobilization %.4f, tr P_cc %.4f, its cone distance %.4g <FN>); the self-stress"
                  " spreads over ~%.0f contacts, largest change %.3g <FN>\n",
                  b["argmin"]["state_contact"].get<int>(), b["argmin"]["status"].get<std::string>().c_str(),
                  b["argmin"]["mobilization"].get<double>(), b["argmin"]["trace"].get<double>(),
                  b["argmin"]["cone_distance_over_mean_fn"].get<double>(),
                  b["argmin"]["self_stress_participation"].get<double>(),
                  b["argmin"]["self_stress_max_contact_change_over_mean_fn"].get<double>());
  }
}

void write_csv(const std::string& path, const std::vector<json>& rows) {
  write_file_atomic(path, [&](std::ostream& out) {
    out << "state,statuses,active_grains,z_star,sticking,sliding,frictionless,open,unknowns,dofs,rank,h,k,"
           "trivial,nontrivial,h_per_grain,h_per_dof,mobilization_mean,fraction_at_limit,"
           "boundary_distance_over_mean_fn,cone_distance_over_mean_fn,determined_contacts\n";
    for (const auto& j : rows) {
      const auto& c = j["contacts"];
      const auto& t = j["trivial_mechanisms"];
      out << j["state"].get<std::string>() << ',' << j["statuses"].get<std::string>() << ',' << j["active_grains"] << ','
          << format_double(j["z_star"].get<double>()) << ',' << c["sticking"] << ',' << c["sliding"] << ','
          << c["frictionless"] << ',' << c["open"] << ',' << j["unknowns"] << ',' << j["dofs"] << ',' << j["rank"] << ','
          << j["h"] << ',' << j["k"] << ',' << t["translations"].get<int>() + t["free_spins"].get<int>() << ','
          << j["nontrivial_mechanisms"] << ',' << format_double(j["h_per_grain"].get<double>()) << ','
          << format_double(j["h_per_dof"].get<double>()) << ','
          << format_double(j["mobilization"]["mean"].get<double>()) << ','
          << format_double(j["mobilization"]["fraction_at_limit"].get<double>()) << ',';
      if (j.contains("boundary_distance")) {
        const auto& b = j["boundary_distance"];
        auto f = [](const json& v) { return v.is_string() ? v.get<std::string>() : format_double(v.get<double>()); };
        out << f(b["distance_over_mean_fn"]) << ',' << f(b["cone_distance_over_mean_fn"]) << ','
            << b["determined_contacts"].get<int>() << '\n';
      } else {
        out << ",,\n";
      }
    }
  });
}

}  // namespace

Command add_indeterminacy_command(CLI::App& app) {
  auto a = std::make_shared<IndeterminacyArgs>();
  auto* cmd = app.add_subcommand("indeterminacy",
                                 "degree of force indeterminacy h, mechanisms k and friction mobilization of "
                                 "a state's contact network (several states: one CSV row each, e.g. along a path)");
  cmd->add_option("STATE", a->states, "state file(s)")->required();
  cmd->add_option("--statuses", a->statuses,
                  "contact statuses file, one line per State contact: sticking | sliding [sx sy sz] | "
                  "frictionless | open (give one per STATE; default: the state's own statuses)");
  cmd->add_flag("--all-sticking", a->all_sticking, "every frictional contact sticking (ignore sliding flags)");
  cmd->add_option("--stress-rows", a->stress_rows, "macroscopic stress equations: none, diagonal, full")
      ->check(CLI::IsMember({"none", "diagonal", "full"}));
  cmd->add_option("--tol", a->tol, "SuiteSparseQR rank tolerance (default: SPQR's own)");
  cmd->add_option("--bins", a->bins, "mobilization histogram bins")->check(CLI::Range(1, 10000));
  cmd->add_option("--csv", a->csv, "write one row per state to this CSV");
  cmd->add_option("--mobilization", a->mobilization_out,
                  "write the mobilization histograms (JSON; plot with scripts/plot_mobilization.py)");
  cmd->add_flag("--no-distance", a->no_distance,
                "skip the distance of the forces from the boundary of the admissible set (a second QR)");
  cmd->add_flag("--all-contacts", a->all_contacts,
                "evaluate the distance at every contact (statistics; default: only until the exact minimum is certain)");
  cmd->add_option("--block-tol", a->block_tol,
                  "eigenvalues of a contact's self-stress projector block below this count as zero")
      ->check(CLI::Range(1e-16, 1e-2));
  cmd->add_flag("--json", a->as_json, "print JSON");
  return {cmd, [a] {
            if (!a->statuses.empty() && a->statuses.size() != a->states.size())
              throw Error("--statuses: " + std::to_string(a->statuses.size()) + " files for " +
                          std::to_string(a->states.size()) + " states (give one per state)");
            if (!a->statuses.empty() && a->all_sticking) throw Error("--statuses and --all-sticking exclude each other");
            std::vector<json> rows;
            StderrProgress progress("indeterminacy", indeterminacy_progress);
            for (std::size_t k = 0; k < a->states.size(); ++k) {
              progress.set_prefix("indeterminacy " + a->states[k]);
              rows.push_back(analyse(a->states[k], a->statuses.empty() ? "" : a->statuses[k], *a, progress.callback()));
              if (!a->as_json) print_text(rows.back());
            }
            if (a->as_json) std::cout << (rows.size() == 1 ? rows[0] : json(rows)).dump(2) << '\n';
            if (!a->csv.empty()) write_csv(a->csv, rows);
            if (!a->mobilization_out.empty()) {
              json m = json::array();
              for (const auto& j : rows) m.push_back({{"state", j["state"]}, {"mu", j["mu"]}, {"histogram", j["mobilization"]}});
              write_file_atomic(a->mobilization_out, [&](std::ostream& out) { out << m.dump(2) << '\n'; });
            }
            return 0;
          }};
}

}  // namespace qg::cli

namespace qg::cli {

Command add_capacity_command(CLI::App& app) {
  struct Args {
    std::string state, out;
    double pressure = 0;
    int print_level = 0, max_iter = 3000;
    bool as_json = false, contacts = false;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("capacity",
                                 "largest q/P the state's fixed contact network carries with rigid grains "
                                 "(Ipopt; primal and dual certificates checked)");
  cmd->add_option("STATE", a->state, "state file")->required();
  cmd->add_option("--pressure", a->pressure, "lateral stress P [Pa] (default: the state's mean stress)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--ipopt-print-level", a->print_level, "Ipopt print_level (0 silent .. 12)")->check(CLI::Range(0, 12));
  cmd->add_option("--max-iter", a->max_iter, "Ipopt iteration limit")->check(CLI::Range(1, 1000000));
  cmd->add_flag("--json", a->as_json, "print JSON");
  cmd->add_flag("--critical-contacts", a->contacts, "list the critical contacts in the JSON");
  cmd->add_option("--out", a->out, "also write the JSON (with the critical contacts) to this file");
  return {cmd, [a] {
            const State s = read_state(a->state);
            CapacitySettings cs;
            cs.pressure = a->pressure;
            cs.print_level = a->print_level;
            cs.max_iter = a->max_iter;
            StderrProgress progress("capacity " + a->state, [](const Progress& p) {
              char buf[96];
              std::snprintf(buf, sizeof buf, "Ipopt iteration %ld (limit %ld), q/P %.6f", p.done, p.total, p.value);
              return std::string(buf);
            });
            cs.progress = progress.callback();
            RigidCapacity cap(cs);
            const CapacityResult& r = cap.solve(extract_network(s));
            json j = to_json(r, a->contacts);
            j["state"] = a->state;
            j["mu"] = s.material.mu;
            if (!a->out.empty()) {
              json full = to_json(r, true);
              full["state"] = a->state;
              write_file_atomic(a->out, [&](std::ostream& o) { o << full.dump(2) << '\n'; });
            }
            if (a->as_json) {
              std::cout << j.dump(2) << '\n';
            } else {
              std::printf("%s: %s (%s)\n", a->state.c_str(), capacity_status(r.info.status), r.info.message.c_str());
              std::printf("  P %.6g Pa  q/P %.8f  (dual bound %.8f)  %ld iterations, %.2f s\n", r.pressure, r.q_over_p,
                          r.upper_bound, r.info.iterations, r.info.seconds);
              std::printf("  checks: force %.2e P d^2  torque %.2e P d^3  lateral stress %.2e P  cone %.2e <FN>  "
                          "dual repair %.2e\n",
                          r.force_residual, r.torque_residual, r.stress_residual, r.cone_violation, r.dual_repair);
              std::printf("  critical contacts: %d at the Coulomb limit, %d opening\n", r.sliding_critical,
                          r.opening_critical);
            }
            if (r.info.status == Status::Success) return 0;
            if (r.info.status == Status::Unbounded) return 0;
            throw Error("capacity: " + std::string(capacity_status(r.info.status)) + ": " + r.info.message);
          }};
}

}  // namespace qg::cli
