#pragma once
// Hand-built contact networks for the indeterminacy and capacity tests: regular lattices in a
// periodic cell and tiny free clusters (in a cell much larger than the cluster, so nothing
// touches its images). extract_network cannot make the clusters (its rattler removal would
// delete them), so the Network is filled in directly, as extract_network would.
#include "quasigran/statics/network.hpp"

#include <cmath>
#include <map>
#include <tuple>
#include <utility>
#include <vector>

namespace qg::test {

struct Geometry {
  Cell cell;
  double radius = 0.5e-3;
  std::vector<Vec3> x;
  std::vector<std::pair<int, int>> pairs;  // contacts i -> j (n from i to j)
};

inline void frame(const Vec3& n, Vec3& t1, Vec3& t2) {
  int k = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(n[a]) < std::abs(n[k])) k = a;
  t1 = n.cross(Vec3::Unit(k)).normalized();
  t2 = n.cross(t1);
}

// Every contact with unit normal force and no tangential force, Sticking (Frictionless when
// mu = 0); touching grains (h = 0, lever = R).
inline statics::Network make_network(const Geometry& g, double mu, statics::StrainDofs strains) {
  using namespace statics;
  Network net;
  net.cell = g.cell;
  net.volume = g.cell.volume();
  net.material.mu = mu;
  net.law = HertzMindlin::from(net.material);
  net.frictional = mu > 0;
  net.mean_diameter = 2 * g.radius;
  const int n = static_cast<int>(g.x.size());
  for (int a = 0; a < n; ++a) {
    net.active_of_grain.push_back(a);
    net.grain_of_active.push_back(a);
  }
  for (std::size_t k = 0; k < g.pairs.size(); ++k) {
    const auto [i, j] = g.pairs[k];
    NetworkContact c;
    c.state_index = static_cast<int>(k);
    c.i = c.ai = i;
    c.j = c.aj = j;
    c.r = g.cell.min_image(g.x[j] - g.x[i]);
    c.dist = c.r.norm();
    c.n = c.r / c.dist;
    frame(c.n, c.t1, c.t2);
    c.r_eff = g.radius / 2;
    c.lever_i = c.lever_j = c.dist / 2;
    c.fn = 1;
    c.status = net.frictional ? ContactStatus::Sticking : ContactStatus::Frictionless;
    net.contacts.push_back(c);
  }
  net.dofs.active = n;
  net.dofs.rotations = net.frictional;
  net.dofs.strains = static_cast<int>(strains);
  net.assign_rows();
  return net;
}

// Free clusters: grains of radius R touching, in a cell 100 diameters wide.
inline Geometry free_cluster(const std::vector<Vec3>& x_in_diameters, const std::vector<std::pair<int, int>>& pairs) {
  Geometry g;
  const double d = 2 * g.radius;
  g.cell.L = g.cell.L0 = Vec3::Constant(100 * d);
  for (const auto& p : x_in_diameters) g.x.push_back(g.cell.L / 2 + d * p);
  g.pairs = pairs;
  return g;
}
inline Geometry chain(int n) {
  std::vector<Vec3> x;
  std::vector<std::pair<int, int>> p;
  for (int i = 0; i < n; ++i) x.emplace_back(i, 0, 0);
  for (int i = 0; i + 1 < n; ++i) p.emplace_back(i, i + 1);
  return free_cluster(x, p);
}
inline Geometry triangle() {
  return free_cluster({{0, 0, 0}, {1, 0, 0}, {0.5, std::sqrt(3.0) / 2, 0}}, {{0, 1}, {1, 2}, {0, 2}});
}
inline Geometry tetrahedron() {
  const double s3 = std::sqrt(3.0);
  return free_cluster({{0, 0, 0}, {1, 0, 0}, {0.5, s3 / 2, 0}, {0.5, s3 / 6, std::sqrt(2.0 / 3.0)}},
                      {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}});
}

// Simple cubic, n^3 grains (n >= 3: smaller cells would make a grain touch itself's image twice).
inline Geometry simple_cubic(int n) {
  Geometry g;
  const double a = 2 * g.radius;
  g.cell.L = g.cell.L0 = Vec3::Constant(n * a);
  auto id = [n](int i, int j, int k) { return ((i % n) * n + (j % n)) * n + (k % n); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        g.x.push_back(a * Vec3(i, j, k) + Vec3::Constant(a / 2));
        g.pairs.emplace_back(id(i, j, k), id(i + 1, j, k));
        g.pairs.emplace_back(id(i, j, k), id(i, j + 1, k));
        g.pairs.emplace_back(id(i, j, k), id(i, j, k + 1));
      }
  return g;
}

// Face-centred cubic, n^3 conventional cells (4 n^3 grains, 12 contacts each), cube axes along
// the cell axes; n >= 2.
inline Geometry fcc(int n) {
  Geometry g;
  const double A = 2 * g.radius * std::sqrt(2.0);  // nearest neighbours at A / sqrt(2) = 2R
  g.cell.L = g.cell.L0 = Vec3::Constant(n * A);
  const int m = 2 * n;  // half-lattice-constant grid
  std::map<std::tuple<int, int, int>, int> index;
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j)
      for (int k = 0; k < m; ++k)
        if ((i + j + k) % 2 == 0) {
          index[{i, j, k}] = static_cast<int>(g.x.size());
          g.x.push_back(A / 2 * Vec3(i, j, k) + Vec3::Constant(A / 4));
        }
  const int dirs[6][3] = {{1, 1, 0}, {1, -1, 0}, {1, 0, 1}, {1, 0, -1}, {0, 1, 1}, {0, 1, -1}};
  for (const auto& [key, id] : index) {
    const auto [i, j, k] = key;
    for (const auto& d : dirs)
      g.pairs.emplace_back(id, index.at({(i + d[0] + m) % m, (j + d[1] + m) % m, (k + d[2] + m) % m}));
  }
  return g;
}

}  // namespace qg::test
