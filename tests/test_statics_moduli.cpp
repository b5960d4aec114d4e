// Static solver, milestone 2: elastic moduli by static condensation. Closed forms on lattices
// (simple cubic, FCC), rattlers, free spins (2-contact grains), mechanisms, regularization.
#include "quasigran/analysis/packing.hpp"
#include "quasigran/core/contacts_from_geometry.hpp"
#include "quasigran/md/engine.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/statics/lattices.hpp"
#include "quasigran/statics/moduli.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

using namespace qg;
using namespace qg::statics;

namespace {

const double kA = 1e-3;        // grain diameter
const double kH = 1e-4 * kA;   // overlap of the lattices

struct PairStiffness {
  double kn, kt;
};
PairStiffness stiffness_at(double h, const Material& m = {}) {
  const HertzMindlin law = HertzMindlin::from(m);
  const double kn = law.normal.stiffness(h, kA / 4);
  return {kn, law.tangential.stiffness(kn)};
}

ModuliResult moduli_of(const State& s, double regularization = 1e-10) {
  ModuliSettings set;
  set.condensation.regularization = regularization;
  ModuliSolver solver(set);
  solver.compute(s);
  EXPECT_TRUE(solver.info().ok()) << solver.info().message;
  return solver.result();
}

double max_abs_diff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  double m = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a.data()[i] - b.data()[i]));
  return m;
}

}  // namespace

// Simple cubic, spacing s = a - h: sigma_11 = fn / s^2, so C11 = KN / s, C12 = 0 (no Poisson
// effect), and a shear gamma_12 shears the x and y contacts tangentially by s gamma / 2:
// energy 2 x KT (s gamma/2)^2 / 2 per volume s^3 gives C66 = KT / (2 s). Every grain is a centre
// of symmetry, so the affine field is in equilibrium: exact = Voigt.
TEST(StaticsModuli, SimpleCubicClosedForm) {
  const State s = simple_cubic(3, kA, kH, 0.3);
  const ModuliResult r = moduli_of(s);
  const auto [kn, kt] = stiffness_at(kH);
  const double sp = kA - kH;
  const double c11 = kn / sp, c44 = kt / (2 * sp);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(r.C(a, a), c11, 1e-9 * c11);
    EXPECT_NEAR(r.C(a + 3, a + 3), c44, 1e-9 * c11);
    EXPECT_NEAR(r.C(a, (a + 1) % 3), 0, 1e-9 * c11);
  }
  EXPECT_LT(max_abs_diff(r.C, r.C_voigt), 1e-9 * c11);
  EXPECT_NEAR(r.exact.E_m, c11, 1e-9 * c11);
  EXPECT_NEAR(r.exact.nu_m, 0, 1e-9);
  EXPECT_NEAR(r.exact.bulk, c11 / 3, 1e-9 * c11);
  EXPECT_FALSE(r.mechanism);
}

// FCC (4 grains per cube of side s sqrt 2, 12 contacts along <110>, volume s^3/sqrt2 per grain):
// C_kl = (1/V) sum_c (B_k r)^T k (B_l r) gives
//   C11 = sqrt2 (KN + KT) / s,  C12 = sqrt2 (KN - KT) / (2 s),  C44 = (KN + KT) / (sqrt2 s)
// (with KT = 0 the Cauchy relations C12 = C44 = C11/2 of central forces). Every grain is a centre
// of symmetry and the torques of the affine field cancel by cubic symmetry: exact = Voigt.
TEST(StaticsModuli, FccClosedForm) {
  const State s = fcc(2, kA, kH, 0.3);
  ASSERT_EQ(s.grains.size(), 32u);
  ASSERT_EQ(s.contacts.size(), 32u * 6);
  const ModuliResult r = moduli_of(s);
  const auto [kn, kt] = stiffness_at(kH);
  const double sp = kA - kH, r2 = std::sqrt(2.0);
  const double c11 = r2 * (kn + kt) / sp, c12 = r2 * (kn - kt) / (2 * sp), c44 = (kn + kt) / (r2 * sp);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(r.C(a, a), c11, 1e-9 * c11);
    EXPECT_NEAR(r.C(a, (a + 1) % 3), c12, 1e-9 * c11);
    EXPECT_NEAR(r.C(a + 3, a + 3), c44, 1e-9 * c11);
  }
  EXPECT_LT(max_abs_diff(r.C, r.C_voigt), 1e-9 * c11);
  // Cubic crystal, axial loading along <100>: E = (C11 - C12)(C11 + 2 C12) / (C11 + C12).
  EXPECT_NEAR(r.exact.E_m, (c11 - c12) * (c11 + 2 * c12) / (c11 + c12), 1e-9 * c11);
  EXPECT_NEAR(r.exact.nu_m, c12 / (c11 + c12), 1e-9);
  EXPECT_NEAR(r.exact.bulk, (c11 + 2 * c12) / 3, 1e-9 * c11);
}

// A grain in the body-centre hole of the simple cubic lattice, touching nothing: a rattler,
// removed; the moduli are those of the lattice alone.
TEST(StaticsModuli, RattlerIsRemovedAndChangesNothing) {
  const State plain = simple_cubic(3, kA, kH, 0.3);
  State s = plain;
  s.grains.add(Vec3::Constant(0.75 * (kA - kH)), 0.3 * kA);
  s.contacts = contacts_from_geometry(s);
  ASSERT_EQ(s.contacts.size(), plain.contacts.size());
  const ModuliResult r = moduli_of(s), ref = moduli_of(plain);
  EXPECT_EQ(r.rattlers, 1u);
  EXPECT_EQ(r.active_grains, 27);
  EXPECT_LT(max_abs_diff(r.C, ref.C), 1e-12 * ref.C(0, 0));
}

// Chains along x (spacing a - h), far apart in y and z: every grain has 2 contacts and spins
// freely about its chain, the chains slide past each other. K_gg is singular many times over;
// the condensation must not fail. Exact: only C11 = KN (a-h) / (sy sz) survives; the shears that
// the affine field loads tangentially are relaxed by rolling, and e22, e33 meet no contact:
// a mechanism, reported.
TEST(StaticsModuli, FreeSpinChainsAreAMechanismNotACrash) {
  const double sx = kA - kH, sy = 1.3 * kA;
  const State s = orthorhombic_lattice(3, Vec3(sx, sy, sy), kA, 0.3);
  ASSERT_EQ(s.contacts.size(), 27u);
  const ModuliResult r = moduli_of(s);
  EXPECT_EQ(r.two_contact_grains, 27);
  const auto [kn, kt] = stiffness_at(kH);
  const double c11 = kn * sx / (sy * sy);
  EXPECT_NEAR(r.C(0, 0), c11, 1e-9 * c11);
  for (Eigen::Index i = 0; i < r.C.size(); ++i)
    if (i != 0) {
      EXPECT_NEAR(r.C.data()[i], 0, 1e-8 * c11) << i;
    }
  EXPECT_GT(r.C_voigt(5, 5), 0.1 * kt * sx / (sy * sy));  // the affine estimate is not exact here
  EXPECT_TRUE(r.mechanism);
  EXPECT_FALSE(r.exact.defined);  // no stiffness for e22: E_m undefined, not a number made up
  EXPECT_LT(r.residual, 1e-9);
}

// Frictionless simple cubic: no rotations, no tangential stiffness, so shear meets nothing:
// a macroscopic mechanism (C44 = 0), while axial loading is still well defined.
TEST(StaticsModuli, FrictionlessSimpleCubicShearIsAMechanism) {
  const State s = simple_cubic(3, kA, kH, 0.0);
  const ModuliResult r = moduli_of(s);
  const auto [kn, kt] = stiffness_at(kH);
  (void)kt;
  EXPECT_TRUE(r.mechanism);
  EXPECT_NE(r.mechanism_detail.find("2e"), std::string::npos) << r.mechanism_detail;
  EXPECT_TRUE(r.exact.defined);
  EXPECT_NEAR(r.exact.E_m, kn / (kA - kH), 1e-9 * kn / kA);
}

// A real packing with free spins (C state at 10 kPa: grains with 2 contacts), and the effect of
// the regularization: 100x larger shift, same moduli to 1e-6 (measured 4e-8 on E_m; this network has
// soft modes, so S is conditioned at ~1e-7).
TEST(StaticsModuli, FreeSpinsInAPackingAndRegularizationEffect) {
  const State s = read_state(std::string(QG_DATA_DIR) + "/states/C-1-10000.state");
  const ModuliResult r = moduli_of(s, 1e-10), r2 = moduli_of(s, 1e-8);
  EXPECT_GT(r.two_contact_grains, 0);
  EXPECT_LT(r.residual, 1e-9);
  EXPECT_FALSE(r.mechanism);
  EXPECT_LT(max_abs_diff(r.C, r2.C), 1e-6 * r.C.cwiseAbs().maxCoeff());
  // Relaxation only softens: exact <= Voigt for every modulus (C_voigt - C is PSD).
  EXPECT_LT(r.exact.E_m, r.voigt.E_m);
  EXPECT_LT(r.exact.bulk, r.voigt.bulk);
  EXPECT_LT(r.exact.shear, r.voigt.shear);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(r.C_voigt - r.C);
  EXPECT_GT(eig.eigenvalues()[0], -1e-9 * r.C(0, 0));
}

namespace {
// Contact stress of the state after an axial strain e applied by the MD engine (NCC, cell fixed
// laterally) through the strain rate over `ramp` steps, then relaxed with damping to force and
// torque balance < 1e-7 a^2 P. Through the strain rate, so that the incremental tangential law
// sees the affine displacement (a jump of the positions would load only the normal springs).
Mat3 md_relaxed_stress(State s, double e) {
  s.material.zeta = 0.7;
  Control fixed;
  for (auto& a : fixed.axis) a = {AxisMode::StrainRate, 0.0};
  s.control = fixed;
  for (auto& v : s.grains.v) v.setZero();
  for (auto& w : s.grains.w) w.setZero();
  md::Settings set;
  set.ncc = true;
  set.pressure_scale = contact_stress(s).trace() / 3;
  md::Engine eng(s, set);
  const long ramp = 2000;
  Control loading = fixed;
  loading.axis[0] = {AxisMode::StrainRate, e / (static_cast<double>(ramp) * eng.dt())};
  eng.set_control(loading);
  eng.run(ramp);
  eng.set_control(fixed);
  for (long k = 0; k < 100000; k += 500) {
    eng.run(500);
    const auto eq = eng.equilibrium();
    if (eq.force < 1e-7 && eq.torque < 1e-7) break;
  }
  EXPECT_LT(eng.equilibrium().force, 1e-7);
  return eng.stress();
}
}  // namespace

// One contact law, two uses, at the level of the moduli: the MD engine (NCC, damped relaxation)
// after +-1e-6 axial strain gives the first column of the condensed stiffness tensor.
TEST(StaticsModuli, FirstColumnAgreesWithMdRelaxation) {
  const State s = read_state(std::string(QG_DATA_DIR) + "/states/A-1-100000.state");
  ModuliSettings ms;
  ms.strains = StrainDofs::Diagonal;
  ModuliSolver solver(ms);
  solver.compute(s);
  ASSERT_TRUE(solver.info().ok()) << solver.info().message;
  const Eigen::MatrixXd& C = solver.result().C;
  const double e = 1e-6;  // central difference: the initial imbalance and the quadratic terms cancel
  const Mat3 sp = md_relaxed_stress(s, e), sm = md_relaxed_stress(s, -e);
  for (int a = 0; a < 3; ++a) {
    const double md = (sp(a, a) - sm(a, a)) / (2 * e);
    EXPECT_NEAR(md, C(a, 0), 0.01 * C(0, 0)) << "C" << a + 1 << "1";
    std::printf("C%d1: MD %.5g MPa, static %.5g MPa\n", a + 1, md / 1e6, C(a, 0) / 1e6);
  }
}

// A nearly isostatic network: the A state at 10 kPa without friction has about 3 N* contacts
// (frictionless isostaticity). Its moduli are defined (no mechanism), but the shear modulus nearly
// vanishes against the bulk one, while the affine estimate knows nothing of it.
TEST(StaticsModuli, NearlyIsostaticFrictionlessNetworkHasVanishingShear) {
  State s = read_state(std::string(QG_DATA_DIR) + "/states/A-1-10000.state");
  s.material.mu = 0;
  const ModuliResult r = moduli_of(s);
  EXPECT_NEAR(r.contacts, 3 * r.active_grains, 0.02 * 3 * r.active_grains);  // measured 1469 vs 1455
  EXPECT_FALSE(r.mechanism);
  EXPECT_LT(r.exact.shear, 0.05 * r.exact.bulk);  // measured 0.017
  EXPECT_GT(r.voigt.shear, 0.5 * r.voigt.bulk);   // measured 0.60
}
