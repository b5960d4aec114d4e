// The threads' work split of the MD loops (md/work_split.hpp): contiguous ranges that cover every
// block once, shares that follow the measured speeds, and the guards on them.
#include "quasigran/md/work_split.hpp"

#include <gtest/gtest.h>

namespace {

using qg::md::WorkSplit;

std::size_t blocks_of(const WorkSplit& s, int t) {
  const auto r = s.range(t, s.threads());
  return r.end - r.begin;
}

void expect_cover(const WorkSplit& s, std::size_t blocks, int team) {
  std::size_t next = 0;
  for (int t = 0; t < team; ++t) {
    const auto r = s.range(t, team);
    EXPECT_EQ(r.begin, next) << "thread " << t;
    EXPECT_LE(r.begin, r.end);
    next = r.end;
  }
  EXPECT_EQ(next, blocks);
}

TEST(WorkSplit, EqualAtFirstAndCoversEveryBlockOnce) {
  WorkSplit s;
  s.resize(3, 100);
  expect_cover(s, 100, 3);
  EXPECT_EQ(blocks_of(s, 0), 33u);
  EXPECT_EQ(blocks_of(s, 1), 34u);
  expect_cover(s, 100, 2);  // a team of another size: equal split
  expect_cover(s, 100, 5);
  s.resize(3, 7);  // a list rebuild: the same shares over the new blocks
  expect_cover(s, 7, 3);
}

TEST(WorkSplit, SharesMoveHalfwayToTheMeasuredSpeeds) {
  WorkSplit s;
  s.resize(2, 1000);
  // Thread 1 takes twice as long per block as thread 0: speeds 2 : 1, target shares 2/3, 1/3.
  const int window = 4;
  for (int step = 0; step < window; ++step) {
    s.record(0, static_cast<double>(blocks_of(s, 0)));
    s.record(1, 2.0 * static_cast<double>(blocks_of(s, 1)));
    s.end_step(window);
  }
  EXPECT_NEAR(s.shares()[0], 0.5 * 0.5 + 0.5 * 2.0 / 3.0, 1e-12);
  expect_cover(s, 1000, 2);
  for (int round = 0; round < 20; ++round)
    for (int step = 0; step < window; ++step) {
      s.record(0, static_cast<double>(blocks_of(s, 0)));
      s.record(1, 2.0 * static_cast<double>(blocks_of(s, 1)));
      s.end_step(window);
    }
  EXPECT_NEAR(s.shares()[0], 2.0 / 3.0, 1e-3);
  EXPECT_NEAR(static_cast<double>(blocks_of(s, 0)), 2000.0 / 3.0, 1.0);
}

TEST(WorkSplit, NoThreadIsStarvedAndUnmeasuredWindowsChangeNothing) {
  WorkSplit s;
  s.resize(2, 100);
  s.set_shares({1.0, 0.0});
  EXPECT_EQ(blocks_of(s, 1), 0u);
  expect_cover(s, 100, 2);
  // Thread 1 had nothing to time: the window says nothing about it, the shares stay.
  s.record(0, 1.0);
  s.end_step(1);
  EXPECT_DOUBLE_EQ(s.shares()[0], 1.0);
  // An extremely slow thread keeps at least a fifth of an equal share.
  s.set_shares({0.5, 0.5});
  for (int k = 0; k < 50; ++k) {
    s.record(0, 1e-6);
    s.record(1, 1e3);
    s.end_step(1);
  }
  EXPECT_NEAR(s.shares()[1], 0.1, 1e-12);
  expect_cover(s, 100, 2);
  s.set_shares({0.0, 0.0});  // refused: no shares to normalize
  EXPECT_NEAR(s.shares()[1], 0.1, 1e-12);
}

}  // namespace
