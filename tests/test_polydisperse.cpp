// Unequal spheres (SPEC §1, issue 16): size distributions, the polydisperse gas, the Hertz law of
// an unequal pair against closed forms (force, stiffnesses, damping with m*), the MD time step of
// the stiffest, lightest pair, per-size rattlers, format round trips, and the moduli of a
// rock-salt lattice of two sizes (every contact between unlike spheres) from R*.
// GCC 12 with -march=native warns falsely (-Wmaybe-uninitialized, GCC bug 105593) inside its
// AVX-512 headers where Eigen reduces dynamic-size vectors; the pragma must precede the includes.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include "quasigran/analysis/packing.hpp"
#include "quasigran/core/contact_law.hpp"
#include "quasigran/core/contacts_from_geometry.hpp"
#include "quasigran/core/size_distribution.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/md/engine.hpp"
#include "quasigran/md/gas.hpp"
#include "quasigran/statics/lattices.hpp"
#include "quasigran/statics/moduli.hpp"
#include "quasigran/statics/network.hpp"
#include "state_compare.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>

using namespace qg;
namespace fs = std::filesystem;

namespace {

const Material glass{};
const double kE_star = 0.5 * glass.Et();

std::string temp_file(const std::string& name) {
  return (fs::path(testing::TempDir()) / ("qg-poly-" + std::to_string(::getpid()) + "-" + name)).string();
}

// FNV-1a over the bits of the grains' positions and radii.
std::uint64_t grains_hash(const State& s) {
  std::uint64_t h = 1469598103934665603ULL;
  const auto add = [&](double v) {
    std::uint64_t b;
    std::memcpy(&b, &v, sizeof b);
    for (int k = 0; k < 8; ++k) h = (h ^ ((b >> (8 * k)) & 0xff)) * 1099511628211ULL;
  };
  for (std::size_t k = 0; k < s.grains.size(); ++k) {
    for (int a = 0; a < 3; ++a) add(s.grains.x[k][a]);
    add(s.grains.r[k]);
  }
  return h;
}

void expect_error_mentions(const std::string& text, const std::string& needle) {
  try {
    SizeDistribution::parse(text);
    ADD_FAILURE() << "'" << text << "' was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(SizeDistribution, ParsesAndPrintsTheThreeKinds) {
  const SizeDistribution u = SizeDistribution::parse("uniform:0.7e-3:1.3e-3");
  EXPECT_EQ(u.kind, SizeDistribution::Kind::Uniform);
  EXPECT_EQ(u.d_min(), 0.7e-3);
  EXPECT_EQ(u.d_max(), 1.3e-3);
  EXPECT_DOUBLE_EQ(u.mean(), 1e-3);
  EXPECT_EQ(u.to_string(), "uniform:0.0007:0.0013");
  const SizeDistribution b = SizeDistribution::parse("bidisperse:0.7e-3:1.4e-3:0.5");
  EXPECT_EQ(b.kind, SizeDistribution::Kind::Bidisperse);
  EXPECT_DOUBLE_EQ(b.mean(), 1.05e-3);
  EXPECT_DOUBLE_EQ(b.mean_cube(), 0.5 * (0.343e-9 + 2.744e-9));
  EXPECT_EQ(b.to_string(), "bidisperse:0.0007:0.0014:0.5");
  const SizeDistribution m = SizeDistribution::parse("monodisperse:1e-3");
  EXPECT_EQ(m.kind, SizeDistribution::Kind::Monodisperse);
  EXPECT_EQ(m.d_min(), m.d_max());
  for (const auto& d : {u, b, m}) EXPECT_EQ(SizeDistribution::parse(d.to_string()).to_string(), d.to_string());
  // Uniform in diameter: <d^3> = (D2^4 - D1^4) / (4 (D2 - D1)).
  EXPECT_NEAR(u.mean_cube(), (std::pow(1.3e-3, 4) - std::pow(0.7e-3, 4)) / (4 * 0.6e-3), 1e-24);
}

TEST(SizeDistribution, MalformedValuesAreRefusedWithTheReason) {
  expect_error_mentions("gaussian:1e-3:1e-4", "unknown kind 'gaussian'");
  expect_error_mentions("uniform:1e-3", "expected uniform:DMIN:DMAX");
  expect_error_mentions("uniform:1e-3:2e-3:3e-3", "expected uniform:DMIN:DMAX");
  expect_error_mentions("uniform:1e-3:abc", "DMAX 'abc' is not a number");
  expect_error_mentions("uniform:1e-3:1e-3x", "is not a number");
  expect_error_mentions("uniform:1.3e-3:0.7e-3", "DMAX must exceed DMIN");
  expect_error_mentions("uniform:-1e-3:1e-3", "DMIN must be positive");
  expect_error_mentions("uniform:0:1e-3", "DMIN must be positive");
  expect_error_mentions("uniform:1e-4:2e-3", "d_max/d_min exceeds 10");
  expect_error_mentions("bidisperse:1e-3:2e-3", "expected bidisperse:D1:D2:X1");
  expect_error_mentions("bidisperse:1e-3:2e-3:1.5", "X1");
  expect_error_mentions("bidisperse:1e-3:2e-3:nan", "X1 'nan' is not a number");
  expect_error_mentions("bidisperse:1e-3:1e-3:0.5", "D1 equals D2");
  expect_error_mentions("", "unknown kind ''");
  expect_error_mentions("uniform::1e-3", "DMIN '' is not a number");
}

TEST(SizeDistribution, SamplesFollowTheDistribution) {
  const auto d = SizeDistribution::parse("bidisperse:0.7e-3:1.4e-3:0.3").sample(1001, 5);
  EXPECT_EQ(std::count(d.begin(), d.end(), 0.7e-3), 300);  // round(0.3 x 1001)
  EXPECT_EQ(std::count(d.begin(), d.end(), 1.4e-3), 701);
  EXPECT_TRUE(std::is_sorted(d.begin(), d.end(), std::greater<>()));  // largest first
  const SizeDistribution u = SizeDistribution::parse("uniform:0.7e-3:1.3e-3");
  const auto s = u.sample(1000, 5);
  EXPECT_GE(*std::min_element(s.begin(), s.end()), 0.7e-3);
  EXPECT_LE(*std::max_element(s.begin(), s.end()), 1.3e-3);
  // Stratified: the k-th smallest lies in the k-th of 1000 equal slices, so the mean and the
  // mean cube are within a slice width of the distribution's.
  std::vector<double> up(s.rbegin(), s.rend());
  for (std::size_t k = 0; k < up.size(); ++k) {
    EXPECT_GE(up[k], 0.7e-3 + 0.6e-3 * static_cast<double>(k) / 1000 - 1e-18);
    EXPECT_LE(up[k], 0.7e-3 + 0.6e-3 * static_cast<double>(k + 1) / 1000 + 1e-18);
  }
  double mean = 0, cube = 0;
  for (double x : s) mean += x / 1000, cube += x * x * x / 1000;
  EXPECT_NEAR(mean, u.mean(), 0.6e-6);
  EXPECT_NEAR(cube, u.mean_cube(), 3 * 1.3e-3 * 1.3e-3 * 0.6e-6);
  EXPECT_NE(u.sample(1000, 6), s);  // the seed matters
}

// The monodisperse path must keep earlier gases bit for bit: the hash is that of
// `quasigran gas --grains 300 --seed 7` before size distributions existed (commit e8a4b3b).
TEST(PolydisperseGas, MonodisperseIsTheEarlierEqualSphereGas) {
  const State s = md::random_gas(300, 0.3, 7, SizeDistribution::monodisperse(1e-3));
  EXPECT_TRUE(s.size_distribution.empty());
  EXPECT_EQ(grains_hash(s), 0x1ca0b787cf1f176bULL) << std::hex << grains_hash(s);
}

TEST(PolydisperseGas, NoOverlapsTheSolidFractionAndTheRecordedDistribution) {
  for (const char* text : {"uniform:0.7e-3:1.3e-3", "bidisperse:0.7e-3:1.4e-3:0.5"}) {
    const SizeDistribution sizes = SizeDistribution::parse(text);
    const State s = md::random_gas(400, 0.3, 11, sizes);
    EXPECT_EQ(s.size_distribution, sizes.to_string());
    EXPECT_NEAR(solid_fraction(s), 0.3, 1e-12);
    for (std::size_t i = 0; i < s.grains.size(); ++i) {
      EXPECT_GE(2 * s.grains.r[i], sizes.d_min());
      EXPECT_LE(2 * s.grains.r[i], sizes.d_max());
      for (std::size_t j = i + 1; j < s.grains.size(); ++j) {
        const double gap = s.cell.min_image(s.grains.x[j] - s.grains.x[i]).norm() - s.grains.r[i] - s.grains.r[j];
        ASSERT_GE(gap, 0.0) << text << ": grains " << i << " and " << j << " overlap";
      }
    }
    const SizeSummary sum = size_summary(s);
    EXPECT_NEAR(sum.mean, sizes.mean(), 0.01 * sizes.mean()) << text;
    // The summary says what the grains were drawn from.
    const auto j = describe(s);
    EXPECT_EQ(j["sizes"]["distribution"], sizes.to_string());
    EXPECT_EQ(j["sizes"]["d_min"].get<double>(), sum.d_min);
    EXPECT_EQ(j["sizes"]["d_max"].get<double>(), sum.d_max);
  }
}

TEST(PolydisperseGas, DistributionSurvivesNativeAndLammpsRoundTrips) {
  State s = md::random_gas(100, 0.3, 2, SizeDistribution::parse("bidisperse:0.7e-3:1.4e-3:0.25"));
  for (const char* ext : {".state", ".data"}) {
    const std::string path = temp_file(std::string("rt") + ext);
    write_state(s, path);
    const State t = read_state(path);
    EXPECT_EQ(t.size_distribution, "bidisperse:0.0007:0.0014:0.25") << ext;
    ASSERT_EQ(t.grains.size(), s.grains.size());
    for (std::size_t k = 0; k < s.grains.size(); ++k) EXPECT_EQ(t.grains.r[k], s.grains.r[k]);
    if (std::string(ext) == ".state") test::expect_same_state(s, t);
    fs::remove(path);
  }
  // An unknown distribution in a state file is an error naming the line.
  const std::string bad = temp_file("bad.state");
  write_state(s, bad);
  std::string text;
  {
    std::ifstream in(bad);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  const auto at = text.find("bidisperse:");
  text.replace(at, 11, "trimodal:");
  {
    std::ofstream out(bad);
    out << text;
  }
  try {
    read_state(bad);
    ADD_FAILURE() << "a state with size_distribution trimodal:... was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown kind 'trimodal'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(":7:"), std::string::npos) << e.what();
  }
  fs::remove(bad);
}

// FN = (4/3) E* sqrt(R*) h^1.5, KN = 2 E* sqrt(R* h), KT = (2-2nu)/(2-nu) KN, viscous force
// 2 zeta sqrt(m* KN) dh/dt with R* = R1 R2/(R1+R2), m* = m1 m2/(m1+m2).
TEST(UnequalPair, HertzForceStiffnessAndDampingClosedForm) {
  const double r1 = 0.35e-3, r2 = 0.7e-3, h = 2e-7;
  const double r_star = r1 * r2 / (r1 + r2);
  const double m1 = 4.0 / 3.0 * std::numbers::pi * r1 * r1 * r1 * glass.density;
  const double m2 = 4.0 / 3.0 * std::numbers::pi * r2 * r2 * r2 * glass.density;
  const double m_star = m1 * m2 / (m1 + m2);
  const double fn = 4.0 / 3.0 * kE_star * std::sqrt(r_star) * std::pow(h, 1.5);
  const double kn = 2 * kE_star * std::sqrt(r_star * h);
  Material m = glass;
  m.zeta = 0.4;
  const HertzMindlin law = HertzMindlin::from(m);
  EXPECT_NEAR(law.normal.force(h, reduced_radius(r1, r2)), fn, 1e-13 * fn);
  EXPECT_NEAR(law.normal.stiffness(h, reduced_radius(r1, r2)), kn, 1e-13 * kn);
  // The contact update of a closing pair along x (MD's and the static solver's one law).
  const Vec3 r(r1 + r2 - h, 0, 0);
  const double closing = 1e-3;  // m/s
  ContactHistory hist;
  const ContactResponse o = update_contact(law, true, r, r1, r2, Vec3(-closing, 0, 0), Vec3::Zero(), Vec3::Zero(),
                                           m_star, 0.0, hist);
  EXPECT_NEAR(o.h, h, 1e-12 * h);
  EXPECT_NEAR(o.fn_el, fn, 1e-9 * fn);
  EXPECT_NEAR(o.kn, kn, 1e-9 * kn);
  EXPECT_NEAR(hist.kt, (2 - 2 * glass.nu) / (2 - glass.nu) * kn, 1e-9 * kn);
  const double viscous = 2 * 0.4 * std::sqrt(m_star * kn) * closing;
  EXPECT_NEAR(o.fn_viscous, viscous, 1e-9 * viscous);
  EXPECT_NEAR(o.f.x(), fn + viscous, 1e-9 * fn);
  // The MD engine takes R* and m* of the pair from the grains' radii and masses.
  State s;
  s.cell.L = s.cell.L0 = Vec3::Constant(6e-3);
  s.material = m;
  s.grains.add(Vec3(2e-3, 3e-3, 3e-3), r1);
  s.grains.add(Vec3(2e-3 + r1 + r2 - h, 3e-3, 3e-3), r2);
  s.grains.v[1] = Vec3(-closing, 0, 0);
  for (auto& ax : s.control.axis) ax = {AxisMode::StrainRate, 0.0};
  s.contacts = contacts_from_geometry(s);
  md::Settings set;
  set.dt = 1e-9;
  md::Engine e(s, set);
  EXPECT_NEAR(e.forces()[1].x(), fn + viscous, 1e-9 * fn);
  EXPECT_NEAR(e.forces()[0].x(), -(fn + viscous), 1e-9 * fn);
}

// The step follows the stiffest, lightest pair: m_min of the lightest grain and KN of two of
// the largest grains (R* = R_max/2) carrying reference_force x P d_max^2.
TEST(UnequalPair, TimeStepOfTheStiffestLightestPair) {
  const State gas = md::random_gas(200, 0.3, 4, SizeDistribution::parse("bidisperse:0.7e-3:1.4e-3:0.5"));
  State s = gas;
  const double P = 100e3;
  s.control = Control::isotropic(P);
  const md::Settings set;
  const md::Engine e(s, set);
  const double d_max = 1.4e-3, r_star = d_max / 4;
  const double f_ref = set.reference_force * P * d_max * d_max;
  const double h = std::pow(f_ref / (4.0 / 3.0 * kE_star * std::sqrt(r_star)), 2.0 / 3.0);
  const double kn = 2 * kE_star * std::sqrt(r_star * h);
  const double m_min = 4.0 / 3.0 * std::numbers::pi * std::pow(0.35e-3, 3) * glass.density;
  EXPECT_NEAR(e.dt(), set.dt_safety * std::sqrt(m_min / kn), 1e-9 * e.dt());
}

// Rattlers and z* per size class, on a hand-built bidisperse state: a frictional tetrahedron of
// large grains (each grain 3 contacts: none a rattler) and a small grain touching one of them
// (1 contact: a rattler).
TEST(UnequalPair, RattlersPerSizeClass) {
  State s;
  s.cell.L = s.cell.L0 = Vec3::Constant(20e-3);
  const double R = 0.7e-3, r = 0.35e-3, h = 1e-6, d = 2 * R - h;
  const Vec3 c(10e-3, 10e-3, 10e-3);
  s.grains.add(c, R);
  s.grains.add(c + Vec3(d, 0, 0), R);
  s.grains.add(c + Vec3(d / 2, d * std::sqrt(3.0) / 2, 0), R);
  s.grains.add(c + Vec3(d / 2, d * std::sqrt(3.0) / 6, d * std::sqrt(2.0 / 3.0)), R);
  s.grains.add(c - Vec3(R + r - h, 0, 0), r);
  s.contacts = contacts_from_geometry(s);
  ASSERT_EQ(s.contacts.size(), 7u);
  const Coordination z = coordination(s);
  const auto classes = size_classes(s, z);
  ASSERT_EQ(classes.size(), 2u);
  EXPECT_EQ(classes[0].d_lo, 2 * r);
  EXPECT_EQ(classes[0].grains, 1u);
  EXPECT_EQ(classes[0].rattlers, 1u);
  EXPECT_EQ(classes[0].rattler_fraction, 1.0);
  EXPECT_EQ(classes[1].d_lo, 2 * R);
  EXPECT_EQ(classes[1].grains, 4u);
  EXPECT_EQ(classes[1].rattlers, 0u);
  EXPECT_EQ(classes[1].z_star, 3.0);
  // A uniform distribution: 4 classes of equal width, the largest grain in the last.
  const State u = md::random_gas(200, 0.3, 3, SizeDistribution::parse("uniform:0.7e-3:1.3e-3"));
  const auto cu = size_classes(u, coordination(u));
  ASSERT_EQ(cu.size(), 4u);
  std::size_t total = 0;
  for (const auto& k : cu) {
    total += k.grains;
    EXPECT_NEAR(static_cast<double>(k.grains), 50.0, 2.0);
  }
  EXPECT_EQ(total, 200u);
  EXPECT_EQ(cu[3].d_hi, size_summary(u).d_max);
}

// Rock salt (two sizes alternating on a simple cubic lattice of spacing s = (d1+d2)/2 - h):
// every contact joins unlike spheres, KN = 2 E* sqrt(R* h) with R* = R1 R2/(R1+R2), and the
// moduli are the simple cubic ones with that KN: C11 = KN/s, C12 = 0, C44 = KT/(2 s). Each
// grain is a centre of symmetry and its 6 contacts are alike, so the affine field is in
// equilibrium (exact = Voigt).
TEST(UnequalPair, RockSaltLatticeModuliFollowFromRStar) {
  const double d1 = 0.7e-3, d2 = 1.4e-3, h = 1e-7;
  const State s = statics::rock_salt(4, d1, d2, h, 0.3);
  ASSERT_EQ(s.grains.size(), 64u);
  ASSERT_EQ(s.contacts.size(), 64u * 3);
  for (const Contact& c : s.contacts) ASSERT_NE(s.grains.r[c.i], s.grains.r[c.j]);
  const double r_star = (d1 / 2) * (d2 / 2) / ((d1 + d2) / 2);
  const double kn = 2 * kE_star * std::sqrt(r_star * h);
  const double kt = (2 - 2 * glass.nu) / (2 - glass.nu) * kn;
  const double sp = (d1 + d2) / 2 - h;
  statics::ModuliSettings set;
  set.condensation.regularization = 1e-10;
  statics::ModuliSolver solver(set);
  solver.compute(s);
  ASSERT_TRUE(solver.info().ok()) << solver.info().message;
  const statics::ModuliResult& m = solver.result();
  const double c11 = kn / sp, c44 = kt / (2 * sp);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(m.C(a, a), c11, 1e-9 * c11);
    EXPECT_NEAR(m.C(a + 3, a + 3), c44, 1e-9 * c11);
    EXPECT_NEAR(m.C(a, (a + 1) % 3), 0, 1e-9 * c11);
  }
  EXPECT_NEAR(m.exact.E_m, c11, 1e-9 * c11);
  EXPECT_NEAR(m.exact.nu_m, 0, 1e-9);
  // The pressure of the lattice: sigma = FN / s^2 on each axis.
  const double fn = 4.0 / 3.0 * kE_star * std::sqrt(r_star) * std::pow(h, 1.5);
  EXPECT_NEAR(contact_stress(s).trace() / 3, fn / (sp * sp), 1e-9 * fn / (sp * sp));
  // The network the static solver builds carries R* and the two lever arms per contact.
  const statics::Network net = statics::extract_network(s, statics::NetworkSettings{});
  for (const auto& c : net.contacts) {
    EXPECT_NEAR(c.r_eff, r_star, 1e-15);
    EXPECT_NEAR(c.lever_i + c.lever_j, sp, 1e-15);
    EXPECT_NEAR(std::max(c.lever_i, c.lever_j), d2 / 2 - h / 2, 1e-15);
  }
}

TEST(UnequalPair, RockSaltRefusesOddOrTouchingLikeGrains) {
  EXPECT_THROW(statics::rock_salt(3, 0.7e-3, 1.4e-3, 1e-7, 0.3), Error);
  EXPECT_THROW(statics::rock_salt(4, 0.3e-3, 1.4e-3, 1e-7, 0.3), Error);  // large ones would touch
  EXPECT_THROW(statics::rock_salt(4, 0.7e-3, 1.4e-3, 0.0, 0.3), Error);
}
