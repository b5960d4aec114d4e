#include "quasigran/io/lammps_job.hpp"

#include "quasigran/analysis/packing.hpp"
#include "quasigran/core/contact_law.hpp"
#include "quasigran/io/lammps.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/md/compress.hpp"
#include "quasigran/md/engine.hpp"
#include "quasigran/md/triaxial.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <ostream>
#include <sstream>

namespace qg {

namespace fs = std::filesystem;

double tsuji_alpha(double e) {
  return 1.2728 - 4.2783 * e + 11.087 * e * e - 22.348 * std::pow(e, 3) + 27.467 * std::pow(e, 4) -
         18.022 * std::pow(e, 5) + 4.8218 * std::pow(e, 6);
}

double tsuji_restitution_for_zeta(double zeta) {
  const double alpha = 2.0 * zeta * std::sqrt(1.5);
  // alpha(e) decreases monotonically on [-1, 1], from 89.3 to 3e-4.
  if (!(alpha < tsuji_alpha(-1.0) && alpha > tsuji_alpha(1.0)))
    throw Error("zeta " + format_double(zeta) + " is outside what LAMMPS's tsuji damping can express");
  double lo = -1.0, hi = 1.0;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    (tsuji_alpha(mid) > alpha ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

namespace {

std::string num(double v) { return format_double(v); }

// The dumps' columns: what read_lammps_dump and read_lammps_contacts take.
const char* const kAtomColumns = "id type x y z radius mass vx vy vz omegax omegay omegaz";
const char* const kContactColumns = "c_pp[1] c_pp[2] c_pl[1] c_pl[2] c_pl[3] c_pl[4]";
// Triaxial runs carry the affine streaming velocity; the dumps give the velocity relative to it.
const char* const kTriaxAtomColumns = "id type x y z radius mass v_vx_fluct v_vy_fluct v_vz_fluct omegax omegay omegaz";
const char* const kRow = "${t},${eps_a},${eps_v},${s1},${s2},${s3},${q_over_P},${z},${phi},${ekin}";

void check_options(const LammpsJobSettings& o) {
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) throw Error(std::string(name) + " must be positive, got " + num(v));
  };
  if (o.kind == LammpsJobKind::Compress) positive(o.pressure, "--pressure");
  if (!(o.pressure >= 0) || !std::isfinite(o.pressure)) throw Error("--pressure must be positive, got " + num(o.pressure));
  if (o.zeta > 1) throw Error("--zeta must be in [0, 1], got " + num(o.zeta));
  if (!(o.dt_safety >= 1e-4 && o.dt_safety <= 0.5)) throw Error("--dt-safety must be in [1e-4, 0.5], got " + num(o.dt_safety));
  positive(o.skin, "the Verlet skin");
  positive(o.control_inertia, "--control-inertia");
  positive(o.control_gain, "--control-gain");
  positive(o.inertia, "--inertia");
  if (!(o.strain_max > 0 && o.strain_max < 0.5)) throw Error("--strain-max must be in (0, 0.5), got " + num(o.strain_max));
  if (!(o.record_strain >= 0)) throw Error("--record-strain must be positive, got " + num(o.record_strain));
  if (!(o.control_bandwidth >= 1e-3 && o.control_bandwidth <= 10))
    throw Error("--control-bandwidth must be in [1e-3, 10], got " + num(o.control_bandwidth));
  if (o.max_steps < 0) throw Error("--max-steps must be positive");
  if (o.settle_steps < 0) throw Error("--settle-steps must be >= 0");
  if (o.dump_every < 0) throw Error("--dump-every must be >= 0");
  if (o.check_interval <= 0) throw Error("the equilibrium check interval must be positive");
}

// The directory as LAMMPS will see it: absolute, and one token (LAMMPS splits its input lines at
// whitespace and treats quotes, '$' and '#' specially).
std::string script_dir(const std::string& dir) {
  const std::string abs = fs::absolute(dir).lexically_normal().string();
  for (const char c : abs)
    if (std::isspace(static_cast<unsigned char>(c)) || c == '"' || c == '\'' || c == '$' || c == '#' || c == '&')
      throw Error("--out: the directory '" + abs + "' contains '" + std::string(1, c) +
                  "', which a LAMMPS input line cannot carry in a path");
  std::string out = abs;
  while (out.size() > 1 && out.back() == '/') out.pop_back();
  return out;
}

struct Numbers {  // what the script needs beyond the options
  Material material;
  double P = 0, dt = 0, T = 0, mean_diameter = 0, mean_mass = 0, skin = 0;
  double M = 0, omega = 0, rate = 0;
  long steps = 0, record_steps = 0;
};

Numbers derive_numbers(const State& state, const LammpsJobSettings& o, LammpsJob& job) {
  Numbers n;
  State s = state;
  if (o.mu >= 0) s.material.mu = o.mu;
  if (o.zeta >= 0) s.material.zeta = o.zeta;
  n.material = s.material;
  n.P = o.pressure > 0 ? o.pressure : contact_stress(s).trace() / 3;
  if (!(n.P > 0)) throw Error("the state carries no pressure: give --pressure");
  if (o.kind == LammpsJobKind::Compress) s.control = Control::isotropic(n.P);
  md::Settings settings;
  settings.dt_safety = o.dt_safety;
  settings.skin = o.skin;
  settings.pressure_scale = n.P;
  const md::Engine engine(s, settings);  // the time step rule and the scales, as the MD uses them
  n.dt = engine.dt();
  n.T = engine.inertial_time(n.P);
  n.mean_diameter = engine.mean_diameter();
  n.mean_mass = engine.mean_mass();
  n.skin = o.skin * n.mean_diameter;
  if (o.kind == LammpsJobKind::Compress) {
    n.steps = o.max_steps > 0 ? o.max_steps : md::CompressSettings{}.max_steps;
    n.record_steps = o.check_interval;
  } else {
    n.M = 0.5 * (md::voigt_axis_modulus(s, 1) + md::voigt_axis_modulus(s, 2));
    if (!(n.M > 0)) throw Error("the state has no load-bearing contacts (a triaxial test needs a solid)");
    const double wave_speed = std::sqrt(n.M / (solid_fraction(s) * s.material.density));
    n.omega = o.control_bandwidth * wave_speed / std::max(s.cell.L[1], s.cell.L[2]);
    n.rate = o.inertia / n.T;
    // Quasigran shortens axis 1 by the factor (1 - rate dt) each step and stops once eps_a >=
    // strain_max; fix deform trate follows exp(-rate t): the same to O(rate dt)^2 per step.
    const long to_max = static_cast<long>(std::ceil(-std::log1p(-o.strain_max) / (n.rate * n.dt))) + 1;
    n.steps = o.max_steps > 0 ? std::min(o.max_steps, to_max) : to_max;
    const double record = o.record_strain > 0 ? o.record_strain : std::min(1e-5, o.strain_max / 1000);
    n.record_steps = std::max<long>(1, std::lround(record / (n.rate * n.dt)));
  }
  job.dt = n.dt;
  job.pressure = n.P;
  job.inertial_time = n.T;
  job.rate = n.rate;
  job.steps = n.steps;
  job.lateral_modulus = n.M;
  job.control_omega = n.omega;
  return n;
}

// Units, the data file, the contact law, neighbours, integrator, and the per-step measurements
// every stage uses: the stress tensor of each step (fix ave/time every step, which also makes
// LAMMPS tally the virial every step), z, the solid fraction and the kinetic energy.
void write_setup(std::ostream& o, const Numbers& n, double damp, bool tsuji) {
  const Material& m = n.material;
  o << "units           si\natom_style      sphere\nboundary        p p p\nnewton          off\n"
       "comm_modify     vel yes\nread_data       ${dir}/packing.data\n\n";
  o << "# Hertz-Mindlin, SPEC section 2: FN = (4/3) E* sqrt(R* h) h with E* = E/(2(1-nu^2)) = Et/2;\n"
       "# KT = 8 G* a = (2-2nu)/(2-nu) KN, incremental, rescaled when the contact shrinks; Coulomb\n"
       "# |FT| <= mu FN; normal damping " << (tsuji ? "tsuji: alpha(e) sqrt(m* FN/h) = 2 zeta sqrt(m* KN)" : "none (zeta = 0)")
    << ";\n# no tangential damping; total normal force clipped at zero (limit_damping).\n";
  o << "pair_style      granular\n";
  o << "pair_coeff      * * hertz/material " << num(m.E) << ' ' << num(damp) << ' ' << num(m.nu)
    << " tangential mindlin_rescale/force NULL 0.0 " << num(m.mu) << " damping "
    << (tsuji ? "tsuji" : "velocity") << " limit_damping\n";
  o << "neighbor        " << num(n.skin) << " bin\nneigh_modify    delay 0 every 1 check yes\n";
  o << "timestep        " << num(n.dt) << "\nfix             integrate all nve/sphere\n\n";
  o << "variable        P equal " << num(n.P) << "\nvariable        a equal " << num(n.mean_diameter) << '\n';
  o << "compute         cnt all contact/atom\ncompute         ncnt all reduce sum c_cnt\n"
       "variable        z equal c_ncnt/atoms\n";
  o <<        "variable        phi equal mass(all)/(" << num(m.density) << "*vol)\n"
       "compute         erot all erotate/sphere/atom\ncompute         erotsum all reduce sum c_erot\n"
       "# Stresses (SPEC section 3, compression positive): the pair virial plus the kinetic part of the\n"
       "# velocities relative to the affine field, sum m v_fluct (x) v_fluct (v_k?: here the velocities\n"
       "# themselves, by compute temp; the triaxial stage redefines them). fix ave/time makes LAMMPS\n"
       "# tally the virial on every step, so that any variable may read it.\n"
       "compute         pvir all pressure NULL virial\n"
       "fix             pavg all ave/time 1 1 1 c_pvir[1] c_pvir[2] c_pvir[3]\n"
       "variable        vx_fluct atom vx\nvariable        vy_fluct atom vy\nvariable        vz_fluct atom vz\n"
       "variable        kxx atom mass*v_vx_fluct^2\nvariable        kyy atom mass*v_vy_fluct^2\n"
       "variable        kzz atom mass*v_vz_fluct^2\n"
       "compute         kin all temp\n"
       "variable        kx equal c_kin[1]\nvariable        ky equal c_kin[2]\nvariable        kz equal c_kin[3]\n"
       "variable        s1 equal c_pvir[1]+v_kx/vol\nvariable        s2 equal c_pvir[2]+v_ky/vol\n"
       "variable        s3 equal c_pvir[3]+v_kz/vol\n"
       "variable        ekin equal 0.5*(v_kx+v_ky+v_kz)+c_erotsum\n\n";
}

// SPEC section 3 equilibrium, as md::Engine::equilibrium measures it (the net force here includes
// the viscous normal forces, which vanish with the velocities).
void write_equilibrium_test(std::ostream& o) {
  o << "compute         tq all property/atom tqx tqy tqz\n"
       "variable        fmag atom sqrt(fx^2+fy^2+fz^2)\n"
       "variable        tmag atom sqrt(c_tq[1]^2+c_tq[2]^2+c_tq[3]^2)\n"
       "compute         fmax all reduce max v_fmag v_tmag\n"
       "variable        erot2 atom c_erot*(c_cnt>=2)\ncompute         erot2sum all reduce sum v_erot2\n"
       "variable        ferr equal c_fmax[1]/(v_a^2*v_P)\nvariable        terr equal c_fmax[2]/(v_a^3*v_P)\n"
       "variable        kerr equal (0.5*(v_kx+v_ky+v_kz)+c_erot2sum)/atoms/(v_P*v_a^3)\n"
       // (this LAMMPS has no two-argument max(): max(x, y) = (x + y + |x - y|)/2)
       "variable        serr12 equal 0.5*(abs(v_s1-v_P)+abs(v_s2-v_P)+abs(abs(v_s1-v_P)-abs(v_s2-v_P)))/v_P\n"
       "variable        serr3 equal abs(v_s3-v_P)/v_P\n"
       "variable        serr equal 0.5*(v_serr12+v_serr3+abs(v_serr12-v_serr3))\n"
       "variable        done equal (v_ferr<1e-4)*(v_terr<1e-4)*(v_kerr<1e-8)*(v_serr<1e-4)\n";
  // Thermo output invokes every compute these variables need on the last step of each run,
  // so that the prints after a run may use them (LAMMPS refuses computes that are not current).
  o << "thermo_style    custom step time lx ly lz v_s1 v_s2 v_s3 v_z v_phi v_ekin v_done\n"
       "thermo_modify   norm no format float %.10g\n";
}

// Every axis held at P by md::Engine's stress control: eps_dot = clamp(gain (P - s)/P, -1, 1)
// rate_max, zero inside the deadband; rate_max drops to kSettleInertia / T once the pressure is
// within 1% of P at a check (md::compress_isotropic). `id` names this stage's fixes.
void write_stress_control(std::ostream& o, const std::string& id, const Numbers& n, const LammpsJobSettings& opt) {
  const double rmax0 = opt.control_inertia / n.T;
  const double rmax1 = std::min(opt.control_inertia, md::kSettleInertia) / n.T;
  o << "variable        near_" << id << " equal (step%" << opt.check_interval
    << "==0)*(abs((v_s1+v_s2+v_s3)/3-v_P)<0.01*v_P)\n";
  o << "fix             latch_" << id << " all ave/time 1 1 1 v_near_" << id << " ave running\n";
  o << "variable        rmax_" << id << " equal " << num(rmax0) << "+(f_latch_" << id << ">0)*("
    << num(rmax1 - rmax0) << ")\n";
  const char* len[3] = {"lx", "ly", "lz"};
  for (int a = 0; a < 3; ++a) {
    const std::string ax = std::to_string(a + 1) + "_" + id;
    o << "variable        err" << ax << " equal (v_P-v_s" << a + 1 << ")/v_P\n";
    o << "variable        rate" << ax << " equal (abs(v_err" << ax << ")>=" << num(opt.control_deadband)
      << ")*0.5*(abs(" << num(opt.control_gain) << "*v_err" << ax << "+1)-abs(" << num(opt.control_gain) << "*v_err"
      << ax << "-1))*v_rmax_" << id << '\n';  // clamp(x, -1, 1) = (|x + 1| - |x - 1|)/2
    o << "variable        L" << ax << " equal $(" << len[a] << ":%.17g)\n";
    o << "variable        del" << ax << " equal " << len[a] << "*(1-v_rate" << ax << "*dt)-v_L" << ax << '\n';
    o << "variable        dot" << ax << " equal -" << len[a] << "*v_rate" << ax << '\n';
  }
}

// The cell of write_stress_control. remap x: an isotropic affine strain moves contacts only along
// their normals, so the tangential springs miss nothing (see write_triax_control for the rest).
void write_stress_cell(std::ostream& o, const std::string& id) {
  const char* dim[3] = {"x", "y", "z"};
  o << "fix             cell_" << id << " all deform 1";
  for (int a = 0; a < 3; ++a) {
    const std::string ax = std::to_string(a + 1) + "_" + id;
    o << ' ' << dim[a] << " variable v_del" << ax << " v_dot" << ax;
  }
  o << " remap x\n";
}

// Axis 1 at the constant shortening rate, axes 2 and 3 held at P by md::run_triaxial's PI
// controller: eps_dot = u + w e, du/dt = (w^2/4) e, e = (P - s)/M. The integral u is kept by a
// running average of e (fix ave/time ave running) times the number of steps since the start.
// Quasigran's contact law sees the relative velocity minus the affine field's (md::Engine), so an
// anisotropic strain shears the contacts directly. LAMMPS's granular pairs take the relative
// velocity from the atoms' velocities alone: with fix deform's remap x the affine shear would never
// reach the tangential springs. The cell therefore deforms with remap v: the atoms carry the affine
// streaming velocity (velocity ramp), periodic images move with the box, and the stresses subtract
// the streaming part from the kinetic stress, as Quasigran's kinetic stress does.
void write_triax_control(std::ostream& o, const Numbers& n) {
  o << "variable        M equal " << num(n.M) << "\nvariable        w equal " << num(n.omega) << '\n';
  o << "variable        step0 equal $(step)\nvariable        rate1 equal " << num(n.rate) << '\n';
  o << "velocity        all ramp vx $(v_rate1*lx/2:%.17g) $(-v_rate1*lx/2:%.17g) x $(xlo:%.17g) $(xhi:%.17g) "
       "sum yes units box\n";
  const char* len[3] = {"lx", "ly", "lz"};
  for (int a = 1; a < 3; ++a) {
    const std::string ax = std::to_string(a + 1);
    o << "variable        e" << ax << " equal (v_P-v_s" << ax << ")/v_M\n";
    o << "fix             int" << ax << " all ave/time 1 1 1 v_e" << ax << " ave running\n";
    o << "variable        u" << ax << " equal 0.25*v_w^2*dt*f_int" << ax << "*(step-v_step0+1)\n";
    o << "variable        rate" << ax << " equal v_u" << ax << "+v_w*v_e" << ax << '\n';
    o << "variable        L" << ax << "_0 equal $(" << len[a] << ":%.17g)\n";
    o << "variable        del" << ax << " equal " << len[a] << "*(1-v_rate" << ax << "*dt)-v_L" << ax << "_0\n";
    o << "variable        dot" << ax << " equal -" << len[a] << "*v_rate" << ax << '\n';
  }
  // The velocities relative to the affine field: the kinetic stress and the dumps. The lateral rates
  // are those of the last box change, copied by fix ave/time after the fix deform (write_triax_cell):
  // the stresses depend on them, and they on the stresses, a cycle LAMMPS's variables refuse.
  o << "variable        vx_fluct atom vx+v_rate1*(x-0.5*(xlo+xhi))\n"
       "variable        vy_fluct atom vy+f_rate2_last*(y-0.5*(ylo+yhi))\n"
       "variable        vz_fluct atom vz+f_rate3_last*(z-0.5*(zlo+zhi))\n";
  // The kinetic tensor of these velocities: kfl (atom-style variables) for the first step, then
  // compute temp/deform (write_triax_run).
  o << "compute         kfl all reduce sum v_kxx v_kyy v_kzz\ncompute         kdef all temp/deform\n"
       "variable        kx equal c_kfl[1]\nvariable        ky equal c_kfl[2]\nvariable        kz equal c_kfl[3]\n";
}

// The triaxial run. After its first step the kinetic tensor comes from compute temp/deform, which
// subtracts the same streaming field (fix deform's box rates, symmetric about the centre) in
// compiled code: the atom-style variables cost 1.8 times the rest of a 4000-grain step
// (docs/lammps.md). temp/deform reads the rates fix deform sets at the end of each step, and a
// run's initialization zeroes them: hence the first step with the variables, the rest as a
// continuation without initialization (pre no), and the variables again for write_final's run 0.
// Both runs name the test's first and last steps (start, stop), from which fix deform's trate
// measures its time: a second run would otherwise restart the exponential from its own start.
void write_triax_run(std::ostream& o, long steps) {
  const std::string span = " start ${step0} stop $(v_step0+" + std::to_string(steps) + ")";
  o << "run             1" << span << "\n";
  if (steps <= 1) return;
  o << "variable        kx equal c_kdef[1]\nvariable        ky equal c_kdef[2]\nvariable        kz equal c_kdef[3]\n"
    << "run             " << steps - 1 << span << " pre no\n";
}

void write_triax_cell(std::ostream& o, const Numbers& n) {
  o << "fix             cell all deform 1 x trate " << num(-n.rate)
    << " y variable v_del2 v_dot2 z variable v_del3 v_dot3 remap v\n";
  o << "fix             rate2_last all ave/time 1 1 1 v_rate2\nfix             rate3_last all ave/time 1 1 1 v_rate3\n";
}

// The CSV (Quasigran's columns), the dumps Quasigran reads back (import-lammps). Defined before
// the cell's fix deform, so that a row's strains and stresses belong to the same box (LAMMPS
// changes the box at the end of a step, after its forces: the row of step n is the configuration
// Quasigran has after step n - 1, one step of strain behind).
void write_outputs(std::ostream& o, const std::string& job, long every, long dump_every, double t0,
                   const std::string& atom_columns) {
  o << "variable        L1_0 equal $(lx:%.17g)\nvariable        V0 equal $(vol:%.17g)\n";
  o << "variable        t equal " << num(t0) << "+time\n";
  o << "variable        eps_a equal (v_L1_0-lx)/v_L1_0\nvariable        eps_v equal (v_V0-vol)/v_V0\n";
  o << "variable        q_over_P equal (v_s1-0.5*(v_s2+v_s3))/v_P\n";
  o << "fix             csv all print " << every << " \"" << kRow << "\" file ${dir}/" << job
    << ".csv screen no title \"time,eps_a,eps_v,sigma_1,sigma_2,sigma_3,q_over_P,z,solid_fraction,kinetic_energy\"\n";
  o << "compute         pp all property/local patom1 patom2 cutoff radius\n"
       "compute         pl all pair/local dist p1 p2 p3 cutoff radius\n";
  if (dump_every > 0) {
    o << "shell           mkdir -p ${dir}/dump\n";
    o << "dump            atoms all custom " << dump_every << " ${dir}/dump/atoms.*.dump " << atom_columns << '\n';
    o << "dump_modify     atoms sort id format float %.17g time yes\n";
    o << "dump            contacts all local " << dump_every << " ${dir}/dump/contacts.*.dump " << kContactColumns << '\n';
    o << "dump_modify     contacts format float %.17g\n";
  }
  o << "thermo          " << std::max<long>(1000, every) << "\n";
}

void write_final(std::ostream& o, const std::string& job, bool periodic_dumps, const std::string& atom_columns) {
  // The dumps are written by a run of 0 steps: LAMMPS dumps only computes that are current, and
  // the setup of that run evaluates the pair forces of the final box and positions (pair granular
  // leaves the contact history untouched during a setup). This is the configuration Quasigran has
  // after the same number of steps; its row ends the CSV.
  o << "\n# Final state: the dumps import-lammps reads, the last CSV row, and a summary line.\n";
  o << "unfix           csv\n";
  if (periodic_dumps) o << "undump          atoms\nundump          contacts\n";
  o << "dump            final_atoms all custom 1 ${dir}/final.atoms.dump " << atom_columns << '\n'
    << "dump_modify     final_atoms sort id format float %.17g time yes\n"
    << "dump            final_contacts all local 1 ${dir}/final.contacts.dump " << kContactColumns << '\n'
    << "dump_modify     final_contacts format float %.17g\n";
  if (job == "triax")  // the run's initialization zeroes fix deform's rates, which kdef reads
    o << "variable        kx equal c_kfl[1]\nvariable        ky equal c_kfl[2]\nvariable        kz equal c_kfl[3]\n";
  o << "run             0 post no\n";
  o << "print           \"" << kRow << "\" append ${dir}/" << job << ".csv screen no\n";
}

std::string script_text(const State& state, const LammpsJobSettings& opt, const Numbers& n, const LammpsJob& job,
                        const std::string& dir) {
  const bool compress = opt.kind == LammpsJobKind::Compress;
  const std::string name = compress ? "compress" : "triax";
  std::ostringstream o;
  o << "# Written by quasigran export-lammps: the " << (compress ? "isotropic compression" : "triaxial test")
    << " of `quasigran " << name << "` in LAMMPS (pair granular).\n"
    << "#   mpirun -np K lmp -in " << dir << "/in." << name << " [-var dir DIR] [-log DIR/log.lammps]\n"
    << "# Outputs in DIR: " << name << ".csv (Quasigran's columns), " << name
    << ".end, final.atoms.dump + final.contacts.dump (quasigran import-lammps), dump/ when asked.\n"
    << "# " << state.grains.size() << " grains; P = " << num(n.P) << " Pa; dt = " << num(n.dt)
    << " s (dt_safety sqrt(m_min / max(KN_max, KN(10 P a^2))), fixed); T = sqrt(m/(a P)) = " << num(n.T) << " s.\n"
    << "# The data file holds no contact history: every contact starts with zero tangential force.\n";
  o << "variable        dir index " << dir << "\n\n";
  const bool tsuji = n.material.zeta > 0;
  write_setup(o, n, tsuji ? job.tsuji_restitution : 0.0, tsuji);
  write_equilibrium_test(o);
  if (!compress && opt.settle_steps > 0) {
    o << "\n# Settling: every axis held at P (the compress control) until SPEC equilibrium, so that the\n"
         "# tangential forces the data file could not carry build up again before the test.\n";
    write_stress_control(o, "settle", n, opt);
    write_stress_cell(o, "settle");
    o << "fix             halt_settle all halt " << opt.check_interval << " v_done > 0.5 error continue\n";
    o << "thermo          1000\nrun             " << opt.settle_steps << "\n";
    o << "variable        settled equal $(v_done)\nvariable        settle_steps equal $(step)\n";
    o << "unfix           halt_settle\nunfix           cell_settle\nunfix           latch_settle\n\n";
  }
  const std::string atom_columns = compress ? kAtomColumns : kTriaxAtomColumns;
  if (compress) {
    o << "\n# Isotropic compression to P under stress control, stopped at SPEC equilibrium.\n";
    write_stress_control(o, "c", n, opt);
    write_outputs(o, name, n.record_steps, opt.dump_every, state.time, atom_columns);
    write_stress_cell(o, "c");
    o << "fix             halt all halt " << opt.check_interval << " v_done > 0.5 error continue\n";
  } else {
    o << "\n# Triaxial test: axis 1 shortened at I = " << num(opt.inertia) << ", axes 2, 3 at P.\n";
    write_triax_control(o, n);
    write_outputs(o, name, n.record_steps, opt.dump_every, state.time, atom_columns);
    write_triax_cell(o, n);
  }
  if (compress) o << "run             " << n.steps << "\n";
  else write_triax_run(o, n.steps);
  write_final(o, name, opt.dump_every > 0, atom_columns);
  o << "print           \"steps $(step) equilibrium ${done} eps_a ${eps_a} eps_v ${eps_v} q_over_P ${q_over_P} z ${z} "
       "solid_fraction ${phi}"
    << (!compress && opt.settle_steps > 0 ? " settled ${settled} settle_steps ${settle_steps}" : "")
    << "\" file ${dir}/" << name << ".end\n";
  return o.str();
}

}  // namespace

LammpsJob write_lammps_job(const State& state, const LammpsJobSettings& opt, const std::string& dir) {
  check_options(opt);
  if (state.grains.size() < 2) throw Error("the state has fewer than 2 grains");
  const std::string lmp_dir = script_dir(dir);
  LammpsJob job;
  const Numbers n = derive_numbers(state, opt, job);
  job.tsuji_restitution = n.material.zeta > 0 ? tsuji_restitution_for_zeta(n.material.zeta) : 0.0;
  for (const auto& c : state.contacts)
    if (c.fn > 0 && n.material.mu > 0)
      job.max_tangential_ratio = std::max(job.max_tangential_ratio, c.ft.norm() / (n.material.mu * c.fn));
  if (opt.kind == LammpsJobKind::Triax && job.max_tangential_ratio > 0 && opt.settle_steps == 0)
    job.notes.push_back("the state's contacts carry tangential forces (up to " +
                        std::to_string(job.max_tangential_ratio) +
                        " of mu FN) that a LAMMPS data file cannot hold: LAMMPS starts them at zero, out of "
                        "equilibrium; --settle-steps N lets the script restore equilibrium first");
  if (n.material.zeta == 0)
    job.notes.push_back("zeta = 0: no normal damping (as Quasigran with this state); give --zeta to damp");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw Error("--out: cannot create directory '" + dir + "'");
  const std::string name = opt.kind == LammpsJobKind::Compress ? "compress" : "triax";
  job.dir = lmp_dir;
  job.data_file = (fs::path(dir) / "packing.data").string();
  job.script_file = (fs::path(dir) / ("in." + name)).string();
  State out = state;
  out.material = n.material;
  write_file_atomic(job.data_file, [&](std::ostream& os) { write_lammps_data(out, os); });
  const std::string script = script_text(state, opt, n, job, lmp_dir);
  write_file_atomic(job.script_file, [&](std::ostream& os) { os << script; });
  const nlohmann::json summary = {
      {"job", name}, {"grains", state.grains.size()}, {"pressure", n.P}, {"dt", n.dt},
      {"inertial_time", n.T}, {"steps", n.steps}, {"record_steps", n.record_steps},
      {"axial_rate", n.rate}, {"inertia", opt.inertia}, {"strain_max", opt.strain_max},
      {"lateral_modulus", n.M}, {"control_omega", n.omega}, {"settle_steps", opt.settle_steps},
      {"dump_every", opt.dump_every}, {"tsuji_restitution", job.tsuji_restitution},
      {"material", {{"E", n.material.E}, {"nu", n.material.nu}, {"mu", n.material.mu},
                    {"density", n.material.density}, {"zeta", n.material.zeta}}},
      {"max_tangential_over_mu_fn", job.max_tangential_ratio}, {"time0", state.time}};
  write_file_atomic((fs::path(dir) / "export.json").string(),
                    [&](std::ostream& os) { os << summary.dump(2) << '\n'; });
  return job;
}

}  // namespace qg
