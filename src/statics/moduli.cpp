// Elastic moduli of a state (moduli.hpp): condensed stiffness tensor and Voigt estimate.
#include "quasigran/statics/moduli.hpp"

#include "quasigran/analysis/packing.hpp"
#include "quasigran/statics/stiffness.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <limits>

namespace qg::statics {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

const char* kVoigtNames[6] = {"e11", "e22", "e33", "2e23", "2e13", "2e12"};

nlohmann::json matrix_json(const Eigen::MatrixXd& m) {
  nlohmann::json j = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    j.push_back(row);
  }
  return j;
}

nlohmann::json engineering_json(const EngineeringModuli& e) {
  if (!e.defined) return nullptr;
  return {{"E_m", e.E_m},
          {"nu_m", e.nu_m},
          {"young", {e.young[0], e.young[1], e.young[2]}},
          {"poisson", {e.poisson[0], e.poisson[1], e.poisson[2]}},
          {"bulk", e.bulk},
          {"shear", e.shear},
          {"shear_normal", e.shear_normal}};
}

}  // namespace

EngineeringModuli engineering_moduli(const Eigen::MatrixXd& C) {
  EngineeringModuli e;
  if (C.rows() < 3) return e;
  const Eigen::Matrix3d C3 = C.topLeftCorner<3, 3>();
  Eigen::Matrix3d S;
  bool invertible = false;
  double det = 0;
  C3.computeInverseAndDetWithCheck(S, det, invertible, 0.0);
  const double scale = C3.cwiseAbs().maxCoeff();
  if (!invertible || !(std::abs(det) > 1e-12 * scale * scale * scale)) return e;
  e.defined = true;
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    e.young[a] = 1.0 / S(a, a);
    e.poisson[a] = -0.5 * (S(b, a) + S(c, a)) / S(a, a);
  }
  e.E_m = e.young[0];
  e.nu_m = e.poisson[0];
  e.bulk = 1.0 / S.sum();
  e.shear_normal = ((C3(0, 0) - C3(0, 1)) + (C3(1, 1) - C3(1, 2)) + (C3(2, 2) - C3(0, 2))) / 6.0;
  e.shear = C.rows() == 6 ? (C(3, 3) + C(4, 4) + C(5, 5)) / 3.0 : e.shear_normal;
  return e;
}

ModuliSolver& ModuliSolver::compute(const State& state) {
  auto t0 = std::chrono::steady_clock::now();
  result_ = ModuliResult{};
  info_ = SolverInfo{};
  ModuliResult& r = result_;
  NetworkSettings ns;
  ns.strains = settings_.strains;
  ns.all_sticking = true;
  const Network net = extract_network(state, ns);
  const Stiffness st = assemble_stiffness(net);
  r.geometric_ratio = st.geometric_ratio();
  r.active_grains = net.dofs.active;
  r.rattlers = net.rattlers;
  r.contacts = static_cast<int>(net.contacts.size() - net.count(ContactStatus::Open));
  std::vector<int> count(static_cast<std::size_t>(net.dofs.active), 0);
  for (const auto& c : net.contacts)
    if (c.status != ContactStatus::Open) ++count[c.ai], ++count[c.aj];
  for (int k : count) r.two_contact_grains += k == 2;
  r.volume = net.volume;
  r.pressure = contact_stress(state).trace() / 3;
  r.seconds_assembly = seconds_since(t0);

  t0 = std::chrono::steady_clock::now();
  GrainCondensation cond(settings_.condensation);
  cond.compute(st.K, net.dofs.grain_dofs());
  r.seconds_factor = seconds_since(t0);
  info_ = cond.info();
  info_.message = "moduli: " + info_.message;
  info_.seconds = r.seconds_assembly + r.seconds_factor;
  if (!info_.ok()) return *this;
  r.residual = cond.residual();
  r.shift = cond.shift();
  if (!(r.residual <= settings_.residual_tol)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "moduli: condensation residual %.3g above the tolerance %.3g", r.residual,
                  settings_.residual_tol);
    info_.status = Status::NumericalIssue;
    info_.message = buf;
    return *this;
  }
  const int g = net.dofs.grain_dofs(), ne = net.dofs.strains;
  r.C = cond.condensed() / net.volume;
  r.C = 0.5 * (r.C + Eigen::MatrixXd(r.C.transpose()));  // symmetric up to round-off
  r.C_voigt = Eigen::MatrixXd(st.K.bottomRightCorner(ne, ne)) / net.volume;
  (void)g;
  r.exact = engineering_moduli(r.C);
  r.voigt = engineering_moduli(r.C_voigt);

  // Mechanisms: strain modes with no stiffness.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(r.C);
  const Eigen::VectorXd& ev = eig.eigenvalues();  // ascending
  const double top = std::max(std::abs(ev[0]), std::abs(ev[ne - 1]));
  r.min_eigen_ratio = top > 0 ? ev[0] / top : 0.0;
  if (!(r.min_eigen_ratio > settings_.mechanism_tol)) {
    r.mechanism = true;
    r.mechanism_mode = eig.eigenvectors().col(0);
    char buf[96];
    std::snprintf(buf, sizeof buf, "strain mode with no stiffness (eigenvalue %.3g Pa):", ev[0]);
    r.mechanism_detail = buf;
    for (int k = 0; k < ne; ++k)
      if (std::abs(r.mechanism_mode[k]) > 1e-3) {
        std::snprintf(buf, sizeof buf, " %+.3f %s", r.mechanism_mode[k], kVoigtNames[k]);
        r.mechanism_detail += buf;
      }
  }
  info_.message = r.mechanism ? "moduli computed; " + r.mechanism_detail : "moduli computed";
  return *this;
}

nlohmann::json to_json(const ModuliResult& r) {
  nlohmann::json j;
  j["C"] = matrix_json(r.C);
  j["C_voigt"] = matrix_json(r.C_voigt);
  j["exact"] = engineering_json(r.exact);
  j["voigt"] = engineering_json(r.voigt);
  j["mechanism"] = r.mechanism;
  if (r.mechanism) j["mechanism_detail"] = r.mechanism_detail;
  j["min_eigen_ratio"] = r.min_eigen_ratio;
  j["condensation_residual"] = r.residual;
  j["regularization_shift"] = r.shift;
  j["geometric_ratio"] = r.geometric_ratio;
  j["active_grains"] = r.active_grains;
  j["rattlers"] = r.rattlers;
  j["contacts"] = r.contacts;
  j["two_contact_grains"] = r.two_contact_grains;
  j["pressure"] = r.pressure;
  j["volume"] = r.volume;
  j["seconds"] = {{"assembly", r.seconds_assembly}, {"factor_and_condense", r.seconds_factor}};
  j["voigt_order"] = {"11", "22", "33", "23", "13", "12"};
  return j;
}

}  // namespace qg::statics
