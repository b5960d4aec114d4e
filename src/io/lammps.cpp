#include "quasigran/io/lammps.hpp"

#include "quasigran/core/contacts_from_geometry.hpp"
#include "quasigran/core/size_distribution.hpp"
#include "quasigran/io/state_io.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <istream>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace qg {

using io_detail::parse_double;
using io_detail::parse_int;
using io_detail::split;

namespace {

void put(std::string& out, double v) {
  char buf[40];
  const int n = std::snprintf(buf, sizeof buf, "%.17g", v);
  out.append(buf, static_cast<std::size_t>(n));
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

bool starts_numeric(std::string_view t) {
  const char c = t.empty() ? ' ' : t[0];
  return std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.';
}

// Line reader for LAMMPS data files: '#' starts a comment anywhere on a line (the text after it
// is kept separately: "Atoms # sphere" carries the atom style there). One line of push-back.
class DataReader {
 public:
  DataReader(std::istream& in, const std::string& name) : in_(in), name_(name) {}

  // Next line with content (blank and comment-only lines skipped). False at end of input.
  bool next() {
    if (pushed_) {
      pushed_ = false;
      return true;
    }
    while (std::getline(in_, line_)) {
      ++lineno_;
      if (!line_.empty() && line_.back() == '\r') line_.pop_back();
      const auto hash = line_.find('#');
      std::string_view body(line_);
      comment_ = std::string_view();
      if (hash != std::string::npos) {
        comment_ = trim(body.substr(hash + 1));
        body = body.substr(0, hash);
      }
      body_ = trim(body);
      split(body_, tokens_);
      if (tokens_.empty()) continue;
      return true;
    }
    return false;
  }
  bool raw_title() {  // line 1: the title, whatever it holds
    if (!std::getline(in_, line_)) return false;
    ++lineno_;
    title_ = line_;
    return true;
  }
  const std::string& title() const { return title_; }
  void push_back() { pushed_ = true; }

  const std::vector<std::string_view>& tokens() const { return tokens_; }
  std::string_view body() const { return body_; }
  std::string_view comment() const { return comment_; }
  std::string where() const { return name_ + ":" + std::to_string(lineno_); }
  const std::string& name() const { return name_; }

 private:
  std::istream& in_;
  const std::string& name_;
  std::string line_, title_;
  std::string_view body_, comment_;
  std::vector<std::string_view> tokens_;
  int lineno_ = 0;
  bool pushed_ = false;
};

struct Atom {
  long long id = 0;
  double diameter = 0.0, density = 0.0;
  Vec3 x = Vec3::Zero(), v = Vec3::Zero(), w = Vec3::Zero();
  std::string where;  // line, for messages
};

}  // namespace

// The size distribution quasigran writes into the title ("..., size_distribution TEXT");
// empty when the title has none (files from other programs).
static std::string title_size_distribution(const std::string& title, const std::string& name) {
  const std::string key = "size_distribution ";
  const auto at = title.find(key);
  if (at == std::string::npos) return {};
  std::string text = title.substr(at + key.size());
  text = text.substr(0, text.find_first_of(" \t\r,"));
  try {
    return SizeDistribution::parse(text).to_string();
  } catch (const Error& e) {
    throw Error(name + ":1: " + e.what());
  }
}

namespace {

// The header of a data file: the atom count and the box.
struct DataHeader {
  std::size_t atoms = 0;
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();
};

const char* const kLoNames[3] = {"xlo", "ylo", "zlo"};
const char* const kHiNames[3] = {"xhi", "yhi", "zhi"};

// One "lo hi xlo xhi" line; false if the line is not a box line.
bool read_box_line(const DataReader& rd, DataHeader& h, bool have_box[3]) {
  const auto& t = rd.tokens();
  for (int a = 0; a < 3; ++a) {
    if (t.size() == 4 && t[2] == kLoNames[a] && t[3] == kHiNames[a]) {
      h.lo[a] = parse_double(t[0], rd.where(), kLoNames[a]);
      h.hi[a] = parse_double(t[1], rd.where(), kHiNames[a]);
      if (!(h.hi[a] > h.lo[a]))
        throw Error(rd.where() + ": empty box: " + kHiNames[a] + " <= " + kLoNames[a]);
      have_box[a] = true;
      return true;
    }
  }
  return false;
}

// The header lines, up to the first section keyword (left pushed back).
DataHeader read_data_header(DataReader& rd, const std::string& not_data) {
  std::optional<long long> natoms;
  DataHeader h;
  bool have_box[3] = {false, false, false};
  while (rd.next()) {
    const auto& t = rd.tokens();
    if (!starts_numeric(t[0])) {
      rd.push_back();  // first section keyword
      break;
    }
    if (t.size() == 2 && t[1] == "atoms") {
      natoms = parse_int(t[0], rd.where(), "atom count");
      if (*natoms < 0) throw Error(rd.where() + ": negative atom count (wrong count)");
      continue;
    }
    if (read_box_line(rd, h, have_box)) continue;
    if (t.size() == 6 && t[3] == "xy" && t[4] == "xz" && t[5] == "yz") {
      for (int k = 0; k < 3; ++k)
        if (parse_double(t[k], rd.where(), "tilt factor") != 0.0)
          throw Error(rd.where() + ": triclinic box (nonzero tilt factors) is not supported; "
                                   "quasigran cells are orthorhombic");
      continue;
    }
    // Other header lines ("1 atom types", "0 bonds", ...) carry nothing a packing needs.
  }
  if (!natoms) throw Error(rd.name() + not_data + " (no 'N atoms' header line)");
  for (int a = 0; a < 3; ++a)
    if (!have_box[a])
      throw Error(rd.name() + ": LAMMPS data file without a '" + kLoNames[a] + " " + kHiNames[a] +
                  "' header line");
  h.atoms = static_cast<std::size_t>(*natoms);
  return h;
}

// Calls row() for each of the n data lines of the section that starts at `where`.
template <class Row>
void read_section_rows(DataReader& rd, std::size_t n, const char* what, const std::string& where, Row&& row) {
  for (std::size_t k = 0; k < n; ++k) {
    if (!rd.next())
      throw Error(rd.name() + ": truncated file: the " + what + " section at " + where + " has " +
                  std::to_string(k) + " of the " + std::to_string(n) + " atoms announced in the header");
    if (!starts_numeric(rd.tokens()[0]))
      throw Error(rd.where() + ": truncated " + what + " section (or wrong count): " + std::to_string(k) +
                  " of the " + std::to_string(n) + " atoms announced in the header come before '" +
                  std::string(rd.body()) + "'");
    row();
  }
}

// One line of an atom_style sphere Atoms section.
Atom parse_atom_row(const DataReader& rd) {
  const auto& t = rd.tokens();
  const std::string w = rd.where();
  if (t.size() != 7 && t.size() != 10)
    throw Error(w + ": expected 7 or 10 columns for atom_style sphere (atom-ID atom-type "
                    "diameter density x y z [ix iy iz]), found " +
                std::to_string(t.size()));
  Atom at;
  at.id = parse_int(t[0], w, "atom-ID");
  parse_int(t[1], w, "atom-type");
  at.diameter = parse_double(t[2], w, "diameter");
  at.density = parse_double(t[3], w, "density");
  for (int a = 0; a < 3; ++a) at.x[a] = parse_double(t[4 + a], w, "position");
  for (std::size_t k = 7; k < t.size(); ++k) parse_int(t[k], w, "image flag");
  if (!(at.diameter > 0.0))
    throw Error(w + ": atom " + std::to_string(at.id) + " has diameter " + format_double(at.diameter) +
                (at.diameter < 0.0 ? " (negative radius)" : " (zero radius: point particle)"));
  if (!(at.density > 0.0))
    throw Error(w + ": atom " + std::to_string(at.id) + " has density " + format_double(at.density) +
                " (must be > 0)");
  at.where = w;
  return at;
}

using VelocityRow = std::pair<long long, std::pair<Vec3, Vec3>>;

// One line of a Velocities section: atom-ID, velocity, angular velocity.
VelocityRow parse_velocity_row(const DataReader& rd) {
  const auto& t = rd.tokens();
  const std::string w = rd.where();
  if (t.size() != 7)
    throw Error(w + ": expected 7 columns for atom_style sphere velocities (atom-ID vx vy "
                    "vz wx wy wz), found " +
                std::to_string(t.size()));
  Vec3 v, om;
  const long long id = parse_int(t[0], w, "atom-ID");
  for (int a = 0; a < 3; ++a) v[a] = parse_double(t[1 + a], w, "velocity");
  for (int a = 0; a < 3; ++a) om[a] = parse_double(t[4 + a], w, "angular velocity");
  return {id, {v, om}};
}

// "Atoms # sphere": refuses any other atom style named in the section's comment.
void require_sphere_style(const std::string& style, const std::string& where) {
  if (style.empty()) return;
  std::vector<std::string_view> st;
  split(style, st);
  if (st[0] != "sphere")
    throw Error(where + ": atom style '" + std::string(st[0]) +
                "' is not supported (need atom_style sphere: atom-ID atom-type diameter "
                "density x y z)");
}

// The sections after the header: Atoms (required), Velocities (optional), others skipped.
void read_data_sections(DataReader& rd, std::size_t n, std::vector<Atom>& atoms, std::vector<VelocityRow>& vel,
                        bool& have_vel) {
  bool have_atoms = false;
  while (rd.next()) {
    if (starts_numeric(rd.tokens()[0]))
      throw Error(rd.where() + ": numeric data where a section keyword was expected (more lines "
                               "than the " + std::to_string(n) + " atoms of the header? wrong count)");
    const std::string section(rd.body());
    const std::string where = rd.where();
    if (section == "Atoms") {
      if (have_atoms) throw Error(where + ": second Atoms section");
      have_atoms = true;
      require_sphere_style(std::string(rd.comment()), where);
      atoms.reserve(std::min<std::size_t>(n, 1u << 22));
      read_section_rows(rd, n, "Atoms", where, [&] { atoms.push_back(parse_atom_row(rd)); });
    } else if (section == "Velocities") {
      if (have_vel) throw Error(where + ": second Velocities section");
      have_vel = true;
      vel.reserve(std::min<std::size_t>(n, 1u << 22));
      read_section_rows(rd, n, "Velocities", where, [&] { vel.push_back(parse_velocity_row(rd)); });
    } else {
      // Masses, Bonds, Pair Coeffs, ...: not needed for a packing; skip to the next section.
      while (rd.next()) {
        if (!starts_numeric(rd.tokens()[0])) {
          rd.push_back();
          break;
        }
      }
    }
  }
  if (!have_atoms) throw Error(rd.name() + ": LAMMPS data file without an Atoms section");
}

// Sorts the atoms by ID (refusing duplicates) and gives each its Velocities line.
void order_atoms(std::vector<Atom>& atoms, std::vector<VelocityRow>& vel, bool have_vel, const std::string& name) {
  std::sort(atoms.begin(), atoms.end(), [](const Atom& a, const Atom& b) { return a.id < b.id; });
  for (std::size_t k = 1; k < atoms.size(); ++k)
    if (atoms[k].id == atoms[k - 1].id)
      throw Error(atoms[k].where + ": duplicate atom-ID " + std::to_string(atoms[k].id) + " (also at " +
                  atoms[k - 1].where + ")");
  if (!have_vel) return;
  std::sort(vel.begin(), vel.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (std::size_t k = 0; k < atoms.size(); ++k) {
    if (vel[k].first != atoms[k].id) {
      // Either a Velocities ID without atom, a duplicate, or a missing one.
      const auto it = std::lower_bound(vel.begin(), vel.end(), atoms[k].id,
                                       [](const auto& e, long long id) { return e.first < id; });
      const bool present = it != vel.end() && it->first == atoms[k].id;
      throw Error(name + ": Velocities section " +
                  (present ? "lists an atom-ID twice or one that has no atom"
                           : "has no line for atom-ID " + std::to_string(atoms[k].id)));
    }
    atoms[k].v = vel[k].second.first;
    atoms[k].w = vel[k].second.second;
  }
}

// The state of the ordered atoms in the header's box (positions folded into the cell).
State state_of_atoms(const std::vector<Atom>& atoms, const DataHeader& h) {
  State s;
  const double density = atoms.empty() ? s.material.density : atoms[0].density;
  for (const Atom& a : atoms)
    if (a.density != density)
      throw Error(a.where + ": atom " + std::to_string(a.id) + " has density " + format_double(a.density) +
                  " but atom " + std::to_string(atoms[0].id) + " has " + format_double(density) +
                  ": all grains must share one density (one material)");
  s.material.density = density;
  s.cell.L = h.hi - h.lo;
  s.cell.L0 = s.cell.L;
  s.grains.resize(atoms.size());
  for (std::size_t k = 0; k < atoms.size(); ++k) {
    Vec3 y = atoms[k].x - h.lo;
    for (int a = 0; a < 3; ++a) {
      if (!(y[a] >= 0.0 && y[a] < s.cell.L[a])) {  // fold; leave values inside exactly as read
        y[a] -= s.cell.L[a] * std::floor(y[a] / s.cell.L[a]);
        if (y[a] >= s.cell.L[a] || y[a] < 0.0) y[a] = 0.0;
      }
    }
    s.grains.x[k] = y;
    s.grains.r[k] = 0.5 * atoms[k].diameter;
    s.grains.v[k] = atoms[k].v;
    s.grains.w[k] = atoms[k].w;
  }
  return s;
}

}  // namespace

State read_lammps_data(std::istream& in, const std::string& name) {
  DataReader rd(in, name);
  const std::string not_data =
      ": not a quasigran state (no first line 'quasigran-state 1') and not a LAMMPS data file";
  if (!rd.raw_title())
    throw Error(name + ": empty file (not a quasigran state: no first line 'quasigran-state 1')");
  const DataHeader header = read_data_header(rd, not_data);
  std::vector<Atom> atoms;
  std::vector<VelocityRow> vel;
  bool have_vel = false;
  read_data_sections(rd, header.atoms, atoms, vel, have_vel);
  order_atoms(atoms, vel, have_vel, name);
  State s = state_of_atoms(atoms, header);
  s.contacts = contacts_from_geometry(s);
  s.size_distribution = title_size_distribution(rd.title(), name);
  return s;
}

void write_lammps_data(const State& s, std::ostream& out) {
  const auto& g = s.grains;
  const std::size_t n = g.size();
  io_detail::ChunkedText chunks(out);
  std::string& b = chunks.text();
  auto flush = [&](bool force) { chunks.flush(force); };
  b += "LAMMPS data file (atom_style sphere) written by quasigran, time ";
  put(b, s.time);
  if (!s.size_distribution.empty()) b += ", size_distribution " + s.size_distribution;
  b += "\n\n";
  b += std::to_string(n) + " atoms\n1 atom types\n\n";
  const char* names[3] = {"xlo xhi", "ylo yhi", "zlo zhi"};
  for (int a = 0; a < 3; ++a) {
    b += "0 ";
    put(b, s.cell.L[a]);
    b += ' ';
    b += names[a];
    b += '\n';
  }
  b += "\nAtoms # sphere\n\n";
  for (std::size_t k = 0; k < n; ++k) {
    b += std::to_string(k + 1);
    b += " 1 ";
    put(b, 2.0 * g.r[k]);
    b += ' ';
    put(b, s.material.density);
    for (int a = 0; a < 3; ++a) b += ' ', put(b, g.x[k][a]);
    b += " 0 0 0\n";
    flush(false);
  }
  b += "\nVelocities\n\n";
  for (std::size_t k = 0; k < n; ++k) {
    b += std::to_string(k + 1);
    for (int a = 0; a < 3; ++a) b += ' ', put(b, g.v[k][a]);
    for (int a = 0; a < 3; ++a) b += ' ', put(b, g.w[k][a]);
    b += '\n';
    flush(false);
  }
  flush(true);
}

void write_lammps_dump(const State& s, std::ostream& out, std::int64_t timestep) {
  const auto& g = s.grains;
  const std::size_t n = g.size();
  io_detail::ChunkedText chunks(out);
  std::string& b = chunks.text();
  auto flush = [&](bool force) { chunks.flush(force); };
  b += "ITEM: TIMESTEP\n" + std::to_string(timestep) + "\n";
  b += "ITEM: NUMBER OF ATOMS\n" + std::to_string(n) + "\n";
  b += "ITEM: BOX BOUNDS pp pp pp\n";
  for (int a = 0; a < 3; ++a) {
    b += "0 ";
    put(b, s.cell.L[a]);
    b += '\n';
  }
  b += "ITEM: ATOMS id type x y z radius vx vy vz omegax omegay omegaz\n";
  for (std::size_t k = 0; k < n; ++k) {
    b += std::to_string(k + 1);
    b += " 1";
    for (int a = 0; a < 3; ++a) b += ' ', put(b, g.x[k][a]);
    b += ' ';
    put(b, g.r[k]);
    for (int a = 0; a < 3; ++a) b += ' ', put(b, g.v[k][a]);
    for (int a = 0; a < 3; ++a) b += ' ', put(b, g.w[k][a]);
    b += '\n';
    flush(false);
  }
  flush(true);
}

}  // namespace qg
