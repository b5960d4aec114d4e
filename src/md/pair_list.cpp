#include "quasigran/md/pair_list.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>

namespace qg::md {

void PairList::resize(std::size_t m) {
  i.resize(m);
  j.resize(m);
  by_ij.clear();
  const std::size_t mp = padded_size();
  for (auto* v : {&ft[0], &ft[1], &ft[2], &n[0], &n[1], &n[2], &kt, &touching, &sliding, &ri, &rj, &r_eff,
                  &m_red})
    v->assign(mp, 0.0);
  results.assign(mp, Result{});
}

ContactHistory PairList::history(std::size_t p) const {
  ContactHistory out;
  out.ft = Vec3(ft[0][p], ft[1][p], ft[2][p]);
  out.n = Vec3(n[0][p], n[1][p], n[2][p]);
  out.kt = kt[p];
  out.touching = touching[p] != 0.0;
  out.sliding = sliding[p] != 0.0;
  return out;
}

void PairList::set_history(std::size_t p, const ContactHistory& hist) {
  for (int a = 0; a < 3; ++a) {
    ft[a][p] = hist.ft[a];
    n[a][p] = hist.n[a];
  }
  kt[p] = hist.kt;
  touching[p] = hist.touching ? 1.0 : 0.0;
  sliding[p] = hist.sliding ? 1.0 : 0.0;
}

void PairList::build_gather_index(std::size_t n_grains) {
  first.assign(n_grains + 1, 0);
  for (std::size_t p = 0; p < size(); ++p) {
    ++first[i[p] + 1];
    ++first[j[p] + 1];
  }
  for (std::size_t g = 0; g < n_grains; ++g) first[g + 1] += first[g];
  entry.resize(2 * size());
  std::vector<int> fill(first.begin(), first.end() - 1);
  // Pairs are visited in list order, so each grain sums its forces in a fixed order:
  // results do not depend on the number of threads.
  for (std::size_t p = 0; p < size(); ++p) {
    entry[fill[i[p]]++] = static_cast<int>(2 * p);
    entry[fill[j[p]]++] = static_cast<int>(2 * p + 1);
  }
}

void PairList::inherit_history(const PairList& old) {
  // Visit old's pairs in (i, j) order: a merge with this sorted list.
  const std::size_t n_old = old.size();
  const auto old_at = [&](std::size_t k) -> std::size_t { return old.by_ij.empty() ? k : static_cast<std::size_t>(old.by_ij[k]); };
  std::size_t k = 0;
  for (std::size_t p = 0; p < size(); ++p) {
    const auto before = [&](std::size_t q) { return old.i[q] < i[p] || (old.i[q] == i[p] && old.j[q] < j[p]); };
    while (k < n_old && before(old_at(k))) ++k;
    if (k == n_old) break;
    const std::size_t q = old_at(k);
    if (old.i[q] != i[p] || old.j[q] != j[p]) continue;
    for (int a = 0; a < 3; ++a) {
      ft[a][p] = old.ft[a][q];
      n[a][p] = old.n[a][q];
    }
    kt[p] = old.kt[q];
    touching[p] = old.touching[q];
    sliding[p] = old.sliding[q];
    results[p] = old.results[q];
  }
}

void PairList::group_touching_first(std::size_t block) {
  if (!by_ij.empty()) throw Error("PairList::group_touching_first: the list is grouped already");
  const std::size_t m = size();
  std::vector<std::size_t> order(m);
  for (std::size_t b = 0; b < m; b += block) {
    const std::size_t end = std::min(m, b + block);
    std::size_t next = b;
    for (std::size_t p = b; p < end; ++p)
      if (is_touching(p)) order[next++] = p;
    for (std::size_t p = b; p < end; ++p)
      if (!is_touching(p)) order[next++] = p;
  }
  const auto permute = [&](auto& v) {
    auto copy = v;
    for (std::size_t p = 0; p < m; ++p) v[p] = copy[order[p]];
  };
  permute(i);
  permute(j);
  for (auto* v : {&ft[0], &ft[1], &ft[2], &n[0], &n[1], &n[2], &kt, &touching, &sliding, &ri, &rj, &r_eff, &m_red})
    permute(*v);
  permute(results);
  // order[p] is pair p's position before, i.e. its rank in (i, j) order.
  by_ij.resize(m);
  for (std::size_t p = 0; p < m; ++p) by_ij[order[p]] = static_cast<int>(p);
}

namespace {

void append_sorted(PairList& list, int gi, std::vector<int>& js) {
  std::sort(js.begin(), js.end());
  for (int gj : js) {
    list.i.push_back(gi);
    list.j.push_back(gj);
  }
  js.clear();
}

}  // namespace

PairList build_pairs(const std::vector<Vec3>& x, const Cell& cell, double cutoff) {
  const int n = static_cast<int>(x.size());
  const double c2 = cutoff * cutoff;
  std::array<int, 3> nb{};
  for (int a = 0; a < 3; ++a) nb[a] = static_cast<int>(std::floor(cell.L[a] / cutoff));
  PairList list;
  std::vector<int> js;
  const auto close = [&](int a, int b) { return cell.min_image(x[b] - x[a]).squaredNorm() < c2; };

  if (nb[0] < 3 || nb[1] < 3 || nb[2] < 3) {  // small cell: every pair
    for (int a = 0; a < n; ++a) {
      for (int b = a + 1; b < n; ++b)
        if (close(a, b)) js.push_back(b);
      append_sorted(list, a, js);
    }
  } else {
    const Vec3 inv(nb[0] / cell.L[0], nb[1] / cell.L[1], nb[2] / cell.L[2]);
    const auto bin_of = [&](const Vec3& p, int a) {
      return std::clamp(static_cast<int>(p[a] * inv[a]), 0, nb[a] - 1);
    };
    const int nbins = nb[0] * nb[1] * nb[2];
    std::vector<int> head(nbins + 1, 0), members(n), bin(n);
    for (int g = 0; g < n; ++g) {
      bin[g] = (bin_of(x[g], 2) * nb[1] + bin_of(x[g], 1)) * nb[0] + bin_of(x[g], 0);
      ++head[bin[g] + 1];
    }
    for (int b = 0; b < nbins; ++b) head[b + 1] += head[b];
    std::vector<int> fill(head.begin(), head.end() - 1);
    for (int g = 0; g < n; ++g) members[fill[bin[g]]++] = g;

    for (int a = 0; a < n; ++a) {
      const int bx = bin[a] % nb[0], by = (bin[a] / nb[0]) % nb[1], bz = bin[a] / (nb[0] * nb[1]);
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int cx = (bx + dx + nb[0]) % nb[0], cy = (by + dy + nb[1]) % nb[1],
                      cz = (bz + dz + nb[2]) % nb[2];
            const int c = (cz * nb[1] + cy) * nb[0] + cx;
            for (int k = head[c]; k < head[c + 1]; ++k) {
              const int b = members[k];
              if (b > a && close(a, b)) js.push_back(b);
            }
          }
      append_sorted(list, a, js);
    }
  }
  const std::size_t m = list.i.size();
  std::vector<int> keep_i = std::move(list.i), keep_j = std::move(list.j);
  list.resize(m);
  list.i = std::move(keep_i);
  list.j = std::move(keep_j);
  return list;
}

}  // namespace qg::md
