// export-lammps / import-lammps in the library: the job writer (numbers and script), the dump
// readers (round trips through write_lammps_dump and a synthetic contacts dump), bad input.
// The run of an exported script by LAMMPS itself is tests/lammps_crosscheck.sh (ctest).
#include "quasigran/analysis/packing.hpp"
#include "quasigran/core/contact_law.hpp"
#include "quasigran/io/lammps.hpp"
#include "quasigran/io/lammps_job.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/md/engine.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace qg;

namespace {

const std::string kA = std::string(QG_DATA_DIR) + "/states/A-1-100000.state";

fs::path temp_dir(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / ("qg_lmp_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

// A local dump of `s`'s contacts as export-lammps's script writes it: atom1 atom2 dist ftx fty ftz,
// ft on atom1; pairs in random order of their atoms, some listed twice (two ranks).
std::string contacts_dump(const State& s, std::int64_t step, std::mt19937& rng) {
  std::ostringstream o;
  o.precision(17);
  std::vector<std::string> rows;
  for (const auto& c : s.contacts) {
    const Vec3 r = s.cell.min_image(s.grains.x[c.j] - s.grains.x[c.i]);
    const bool swap = rng() % 2;
    const Vec3 ft1 = swap ? Vec3(c.ft) : Vec3(-c.ft);  // force on atom1
    std::ostringstream row;
    row.precision(17);
    row << (swap ? c.j : c.i) + 1 << ' ' << (swap ? c.i : c.j) + 1 << ' ' << r.norm() << ' ' << ft1[0] << ' '
        << ft1[1] << ' ' << ft1[2];
    rows.push_back(row.str());
    if (rng() % 5 == 0) rows.push_back(row.str());
  }
  o << "ITEM: TIMESTEP\n" << step << "\nITEM: NUMBER OF ENTRIES\n" << rows.size() << "\nITEM: BOX BOUNDS pp pp pp\n";
  for (int a = 0; a < 3; ++a) o << "0 " << s.cell.L[a] << '\n';
  o << "ITEM: ENTRIES c_pp[1] c_pp[2] c_pl[1] c_pl[2] c_pl[3] c_pl[4]\n";
  for (const auto& r : rows) o << r << '\n';
  return o.str();
}

}  // namespace

TEST(LammpsJob, TsujiCoefficientMatchesSpecDamping) {
  for (const double zeta : {0.05, 0.3, 0.7, 1.0}) {
    const double e = tsuji_restitution_for_zeta(zeta);
    EXPECT_NEAR(tsuji_alpha(e), 2 * zeta * std::sqrt(1.5), 1e-12) << zeta;
  }
  // The value bench/lammps/in.granular documents for zeta = 0.7.
  EXPECT_NEAR(tsuji_restitution_for_zeta(0.7), -0.0824291893116846, 1e-12);
  EXPECT_THROW(tsuji_restitution_for_zeta(40.0), Error);
}

TEST(LammpsJob, TriaxScriptCarriesTheEngineNumbers) {
  const State s = read_state(kA);
  const fs::path dir = temp_dir("triax");
  LammpsJobSettings o;
  o.kind = LammpsJobKind::Triax;
  o.inertia = 1e-4;
  o.strain_max = 1e-2;
  o.zeta = 0.7;
  o.settle_steps = 5000;
  const LammpsJob job = write_lammps_job(s, o, dir.string());
  // The time step and scales are those of the engine that `quasigran triax` runs.
  md::Settings st;
  st.pressure_scale = job.pressure;
  State copy = s;
  copy.material.zeta = 0.7;
  const md::Engine engine(copy, st);
  EXPECT_DOUBLE_EQ(job.dt, engine.dt());
  EXPECT_NEAR(job.pressure, contact_stress(s).trace() / 3, 1e-9 * job.pressure);
  EXPECT_DOUBLE_EQ(job.rate, 1e-4 / engine.inertial_time(job.pressure));
  // Steps to eps_a = 1e-2 at the rate: (1 - rate dt)^n <= 0.99.
  EXPECT_GE(std::pow(1 - job.rate * job.dt, static_cast<double>(job.steps - 1)), 0.0);
  EXPECT_LE(std::exp(-job.rate * job.dt * static_cast<double>(job.steps - 1)), 0.99);
  EXPECT_GT(std::exp(-job.rate * job.dt * static_cast<double>(job.steps - 2)), 0.99);
  EXPECT_GT(job.max_tangential_ratio, 0.5);  // the A state's contacts carry ft, lost in the data file
  const std::string script = slurp(dir / "in.triax");
  EXPECT_NE(script.find("pair_style      granular"), std::string::npos);
  EXPECT_NE(script.find("damping tsuji"), std::string::npos);
  EXPECT_NE(script.find("timestep        " + format_double(engine.dt())), std::string::npos);
  EXPECT_NE(script.find("x trate " + format_double(-job.rate)), std::string::npos);
  EXPECT_NE(script.find("run             5000"), std::string::npos);  // the settling stage
  // The triaxial steps: the first with the atom-style kinetic sums, the rest continued (pre no)
  // with compute temp/deform, both on the test's own start and stop steps (fix deform's clock).
  const std::string span = " start ${step0} stop $(v_step0+" + std::to_string(job.steps) + ")";
  const std::size_t first = script.find("run             1" + span + "\n");
  const std::size_t rest = script.find("run             " + std::to_string(job.steps - 1) + span + " pre no\n");
  ASSERT_NE(first, std::string::npos);
  ASSERT_NE(rest, std::string::npos);
  const std::size_t kdef = script.find("variable        kx equal c_kdef[1]", first);
  EXPECT_LT(kdef, rest);
  EXPECT_NE(script.find("variable        kx equal c_kfl[1]", rest), std::string::npos);  // the final row
  EXPECT_NE(script.find("file ${dir}/triax.csv"), std::string::npos);
  EXPECT_NE(script.find("variable        dir index " + fs::absolute(dir).lexically_normal().string()),
            std::string::npos);
  // The data file holds the state's grains exactly.
  const State back = read_state((dir / "packing.data").string());
  ASSERT_EQ(back.grains.size(), s.grains.size());
  for (std::size_t k = 0; k < s.grains.size(); ++k) {
    EXPECT_EQ(back.grains.x[k], s.grains.x[k]);
    EXPECT_EQ(back.grains.r[k], s.grains.r[k]);
    EXPECT_EQ(back.grains.v[k], s.grains.v[k]);
  }
  EXPECT_EQ(back.cell.L, s.cell.L);
  fs::remove_all(dir);
}

TEST(LammpsJob, CompressScriptAndOptionChecks) {
  const State s = read_state(kA);
  const fs::path dir = temp_dir("compress");
  LammpsJobSettings o;
  o.kind = LammpsJobKind::Compress;
  o.pressure = 2e5;
  o.zeta = 0;
  const LammpsJob job = write_lammps_job(s, o, dir.string());
  EXPECT_EQ(job.steps, 2'000'000);
  const std::string script = slurp(dir / "in.compress");
  EXPECT_NE(script.find("variable        P equal 200000"), std::string::npos);
  EXPECT_NE(script.find("damping velocity"), std::string::npos);  // zeta = 0: no damping at all
  EXPECT_NE(script.find("fix             halt all halt 200 v_done > 0.5"), std::string::npos);
  auto bad = [&](auto change, const char* what) {
    LammpsJobSettings b = o;
    change(b);
    try {
      write_lammps_job(s, b, dir.string());
      ADD_FAILURE() << "accepted: " << what;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  bad([](LammpsJobSettings& b) { b.pressure = -1; }, "--pressure");
  bad([](LammpsJobSettings& b) { b.strain_max = 0.7; }, "--strain-max");
  bad([](LammpsJobSettings& b) { b.dt_safety = 2; }, "--dt-safety");
  bad([](LammpsJobSettings& b) { b.zeta = 3; }, "--zeta");
  EXPECT_THROW(write_lammps_job(s, o, (dir / "with space").string()), Error);
  fs::remove_all(dir);
}

TEST(LammpsImport, DumpAndContactsRoundTrip) {
  const State s = read_state(kA);
  std::stringstream dump;
  write_lammps_dump(s, dump, 1234);
  Material m = s.material;
  LammpsDumpFrame f = read_lammps_dump(dump, "test.dump", m);
  EXPECT_EQ(f.timestep, 1234);
  ASSERT_EQ(f.state.grains.size(), s.grains.size());
  for (std::size_t k = 0; k < s.grains.size(); ++k) {
    EXPECT_EQ(f.state.grains.x[k], s.grains.x[k]);
    EXPECT_EQ(f.state.grains.r[k], s.grains.r[k]);
    EXPECT_EQ(f.state.grains.v[k], s.grains.v[k]);
    EXPECT_EQ(f.state.grains.w[k], s.grains.w[k]);
  }
  std::mt19937 rng(7);
  std::stringstream cd(contacts_dump(s, 1234, rng));
  const LammpsContactImport r = read_lammps_contacts(cd, "test.contacts", f);
  EXPECT_GT(r.duplicates, 0u);
  ASSERT_EQ(f.state.contacts.size(), s.contacts.size());
  std::size_t sliding = 0;
  for (std::size_t k = 0; k < s.contacts.size(); ++k) {
    const Contact &a = f.state.contacts[k], &b = s.contacts[k];
    EXPECT_EQ(a.i, b.i);
    EXPECT_EQ(a.j, b.j);
    EXPECT_NEAR(a.h, b.h, 1e-12 * b.h + 1e-18);
    EXPECT_NEAR(a.fn, b.fn, 1e-9 * b.fn);
    EXPECT_LT((a.ft - b.ft).norm(), 1e-9 * b.fn) << k;
    EXPECT_EQ(a.sliding, b.sliding) << k;
    sliding += a.sliding;
  }
  EXPECT_EQ(r.sliding, sliding);
  // Same stress as the native state: the import keeps the forces.
  EXPECT_LT((contact_stress(f.state) - contact_stress(s)).norm(), 1e-9 * contact_stress(s).norm());
  EXPECT_NO_THROW(validate_state(f.state));
}

TEST(LammpsImport, BadDumpsAreRefusedWithReasons) {
  const State s = read_state(kA);
  auto expect_error = [](const std::function<void()>& f, const std::string& what) {
    try {
      f();
      ADD_FAILURE() << "accepted: " << what;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  std::stringstream dump;
  write_lammps_dump(s, dump, 10);
  const std::string text = dump.str();
  expect_error([&] { std::stringstream in(text.substr(0, text.find('\n', text.size() / 2) + 1)); read_lammps_dump(in, "t.dump", s.material); },
               "truncated");
  expect_error([&] { std::stringstream in("hello\n"); read_lammps_dump(in, "t.dump", s.material); }, "ITEM: TIMESTEP");
  std::string fixed_box = text;
  fixed_box.replace(fixed_box.find("pp pp pp"), 8, "ff pp pp");
  expect_error([&] { std::stringstream in(fixed_box); read_lammps_dump(in, "t.dump", s.material); }, "periodic");
  std::string no_radius = text;
  no_radius.replace(no_radius.find(" radius "), 8, " charge ");
  expect_error([&] { std::stringstream in(no_radius); read_lammps_dump(in, "t.dump", s.material); }, "radius");

  std::stringstream in(text);
  LammpsDumpFrame f = read_lammps_dump(in, "t.dump", s.material);
  std::mt19937 rng(3);
  expect_error([&] { std::stringstream c(contacts_dump(s, 11, rng)); read_lammps_contacts(c, "t.c", f); }, "step 11");
  std::string cd = contacts_dump(s, 10, rng);
  std::string wrong_atom = cd;
  const auto pos = wrong_atom.find("c_pl[4]\n") + 8;
  wrong_atom.replace(pos, wrong_atom.find(' ', pos) - pos, "99999");
  expect_error([&] { std::stringstream c(wrong_atom); read_lammps_contacts(c, "t.c", f); }, "atom 99999");
  // A distance that does not match the positions: a dump of another step or run.
  std::istringstream rows(cd);
  std::ostringstream moved;
  std::string line;
  int n = 0;
  bool body = false;
  while (std::getline(rows, line)) {
    if (body && n++ == 0) {
      std::istringstream t(line);
      std::string a, b;
      double d;
      t >> a >> b >> d;
      std::string rest;
      std::getline(t, rest);
      line = a + " " + b + " " + format_double(d * 1.01) + rest;
    }
    if (line.rfind("ITEM: ENTRIES", 0) == 0) body = true;
    moved << line << '\n';
  }
  expect_error([&] { std::stringstream c(moved.str()); read_lammps_contacts(c, "t.c", f); }, "dumps of different runs");
}
