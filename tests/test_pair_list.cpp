// The MD pair list: the touching-first grouping within blocks, and history inherited from a
// grouped (unsorted) list by a freshly built, sorted one.
#include "quasigran/md/pair_list.hpp"

#include <gtest/gtest.h>

#include <map>
#include <utility>

namespace {

using qg::md::PairList;

// 40 pairs (k, k + 1 + k % 3) sorted by (i, j); every third one touching, with a history that
// names it (ft x = 100 i + j).
PairList sample() {
  PairList P;
  P.resize(40);
  for (int k = 0; k < 40; ++k) {
    P.i[k] = k;
    P.j[k] = k + 1 + k % 3;
  }
  for (std::size_t p = 0; p < P.size(); ++p) {
    qg::ContactHistory h;
    h.touching = p % 3 == 0;
    h.ft = qg::Vec3(100.0 * P.i[p] + P.j[p], 0, 0);
    h.kt = static_cast<double>(p);
    P.set_history(p, h);
    P.results[p].h = static_cast<double>(P.j[p]);
  }
  return P;
}

TEST(PairList, GroupingPutsTouchingPairsFirstInEachBlockAndKeepsTheirHistory) {
  PairList P = sample();
  const std::size_t block = 16;
  P.group_touching_first(block);
  ASSERT_EQ(P.size(), 40u);
  std::map<std::pair<int, int>, bool> seen;
  for (std::size_t b = 0; b < P.size(); b += block) {
    bool apart_seen = false;
    for (std::size_t p = b; p < std::min(P.size(), b + block); ++p) {
      if (!P.is_touching(p)) apart_seen = true;
      else EXPECT_FALSE(apart_seen) << "touching pair " << p << " after a pair apart in its block";
      // Same block as before (pair k was at index k): a thread's blocks keep their grains.
      EXPECT_EQ(static_cast<std::size_t>(P.i[p]) / block, b / block);
      EXPECT_EQ(P.history(p).ft.x(), 100.0 * P.i[p] + P.j[p]);
      EXPECT_EQ(P.results[p].h, static_cast<double>(P.j[p]));
      EXPECT_TRUE(seen.emplace(std::make_pair(P.i[p], P.j[p]), true).second);
    }
  }
  // by_ij lists the pairs in (i, j) order: pair k of the sorted sample is (k, k + 1 + k % 3).
  ASSERT_EQ(P.by_ij.size(), P.size());
  for (std::size_t k = 0; k < P.size(); ++k) {
    EXPECT_EQ(P.i[P.by_ij[k]], static_cast<int>(k));
    EXPECT_EQ(P.j[P.by_ij[k]], static_cast<int>(k + 1 + k % 3));
  }
  EXPECT_THROW(P.group_touching_first(block), qg::Error);  // its by_ij would no longer hold
  // Stable: touching pairs keep their relative order.
  for (std::size_t p = 1; p < block; ++p) {
    if (P.is_touching(p) && P.is_touching(p - 1)) {
      EXPECT_LT(P.i[p - 1], P.i[p]);
    }
  }
}

TEST(PairList, InheritsHistoryFromAGroupedList) {
  PairList old = sample();
  old.group_touching_first(16);
  PairList fresh = sample();  // sorted, the same pairs; clear its history
  for (std::size_t p = 0; p < fresh.size(); ++p) fresh.set_history(p, qg::ContactHistory{});
  fresh.inherit_history(old);
  for (std::size_t p = 0; p < fresh.size(); ++p) {
    EXPECT_EQ(fresh.is_touching(p), p % 3 == 0) << p;
    EXPECT_EQ(fresh.history(p).ft.x(), 100.0 * fresh.i[p] + fresh.j[p]);
    EXPECT_EQ(fresh.history(p).kt, static_cast<double>(p));
  }
}

}  // namespace
