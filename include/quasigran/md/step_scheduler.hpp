#pragma once
// How md::Engine's threads share a step without barriers, and bitwise as one thread would.
//
// The pair list is cut into fixed blocks of pairs, the grains into fixed blocks of grains, and every
// sum is taken per block and added in block order, so no result depends on who computes a block.
// A WorkSplit gives each thread a contiguous range of pair blocks (and the grain blocks those pairs
// start from), moved every few steps to follow the threads' measured speeds. Each thread's plan puts
// first the blocks that need nothing of another thread; per-thread step counters (signals) let a
// thread wait for the others only before the blocks that read their grains or their pairs. Where a
// grain's leading gather entries are another thread's pairs, that thread sums them right after its
// pairs (GatherLead), and the grain's owner goes on from the sum: the same additions in the same
// order, with one 48-byte sum crossing between cores instead of a record per pair.
#include "quasigran/core/types.hpp"
#include "quasigran/md/pair_list.hpp"
#include "quasigran/md/work_split.hpp"

#include <atomic>
#include <cstddef>
#include <vector>

namespace qg::md {

class StepScheduler {
 public:
  // Thread t's work for the current split and list.
  struct ThreadPlan {
    std::vector<std::size_t> pair_blocks;  // the first own_pair_blocks read only its own grains
    std::size_t own_pair_blocks = 0;
    std::vector<int> foreign_grains;       // the other threads' grains its pairs read
    std::vector<std::size_t> grain_blocks; // the first own_grain_blocks have no other thread's pair
    std::size_t own_grain_blocks = 0;
    WorkSplit::Range leads;                // its slots of the lead sums
  };
  struct GatherLead {
    int count = 0;  // leading gather entries summed by another thread
    int slot = 0;   // where that sum is
  };
  struct PartialSum {
    Vec3 force = Vec3::Zero(), torque = Vec3::Zero();
  };
  // Seconds each thread spent in each phase of the steps: opening kick and drift, pair forces,
  // gather and closing kick, waiting for the other threads (within a step, and in Engine::run()
  // between steps), and the serial part between two steps (thread 0: control, split, rebuilds).
  struct alignas(64) ThreadTimes {
    double drift = 0, pairs = 0, gather = 0, waiting = 0, serial = 0;
  };
  // A plan's size: pair blocks and those reading only the thread's own grains, grain blocks and
  // those with no other thread's pair, the other threads' grains read, the lead sums taken.
  struct PlanSummary {
    std::size_t pair_blocks = 0, own_pair_blocks = 0, grain_blocks = 0, own_grain_blocks = 0, foreign_grains = 0,
                leads = 0;
  };

  // Sizes the signals, timers and split for `threads` threads and list P of `grains` grains, and
  // places the plans (serial; nothing when neither changed). `list_id` changes with every new list.
  void prepare(int threads, const PairList& P, std::size_t grains, long list_id);
  // Places the plans for a team of `team` threads and the current split (serial; nothing when
  // they were placed for these already).
  void place(int team, const PairList& P, std::size_t grains, long list_id);
  bool placed_for(int team) const { return placed_key_.size() > 1 && placed_key_[1] == static_cast<std::size_t>(team); }
  // Thread t's grain blocks: those whose pairs (as i) its pair blocks hold, to a grain block.
  WorkSplit::Range grain_range(int t, int team, const PairList& P, std::size_t grains) const;
  const ThreadPlan& plan(int t) const { return plan_[static_cast<std::size_t>(t)]; }
  const GatherLead& lead(std::size_t grain) const { return lead_[grain]; }
  const PartialSum& lead_sum(int slot) const { return lead_sum_[static_cast<std::size_t>(slot)]; }
  // Thread t's sums of the gather's leading entries, after its pairs.
  void sum_leads(int t, const PairList& P, const std::vector<double>& radii);

  // Step counters: a new step, and each thread's progress through it.
  void next_epoch() { ++epoch_; }
  long epoch() const { return epoch_; }
  void mark_drifted(int t) { drifted_[static_cast<std::size_t>(t)].epoch.store(epoch_, std::memory_order_release); }
  void mark_pairs_done(int t) { pairs_done_[static_cast<std::size_t>(t)].epoch.store(epoch_, std::memory_order_release); }
  void mark_finished(int t, long epoch) { finished_[static_cast<std::size_t>(t)].epoch.store(epoch, std::memory_order_release); }
  bool others_drifted(int t, int team) const { return reached(drifted_, t, team); }
  // Each returns the seconds spent waiting.
  double wait_drifted(int t, int team) const { return wait_all(drifted_, t, team); }
  double wait_pairs_done(int t, int team) const { return wait_all(pairs_done_, t, team); }
  double wait_finished(int t, int team) const { return wait_all(finished_, t, team); }
  // Engine::run(): thread 0 has set up step `epoch`; the others wait for it.
  void release(long epoch) { started_.epoch.store(epoch, std::memory_order_release); }
  double wait_released(long epoch) const;

  // Thread t was busy `seconds` this step; at the end of a step the split may move.
  void record(int t, double seconds) { split_.record(t, seconds); }
  void end_step();
  void set_shares(const std::vector<double>& shares) { split_.set_shares(shares); }
  ThreadTimes& times(int t) { return thread_times_[static_cast<std::size_t>(t)]; }

  // What bench/md_throughput reports.
  const WorkSplit& split() const { return split_; }
  const std::vector<ThreadTimes>& thread_times() const { return thread_times_; }
  std::vector<PlanSummary> plan_summary() const;
  long placements() const { return placements_; }
  double placement_seconds() const { return placement_seconds_; }

 private:
  struct alignas(64) Signal {
    std::atomic<long> epoch{0};
  };
  bool reached(const std::vector<Signal>& signal, int t, int team) const;  // this step's epoch
  double wait_all(const std::vector<Signal>& signal, int t, int team) const;
  std::size_t grain_block_at(std::size_t pair_block, const PairList& P, std::size_t grains) const;
  // The grains whose leading entries another thread sums (lead_), and each thread's of them.
  std::vector<std::vector<int>> place_leads(int team, const PairList& P, std::size_t grains,
                                            const std::vector<int>& pair_block_owner,
                                            const std::vector<int>& grain_block_owner, std::vector<char>& shared);
  void place_blocks(int t, int team, const PairList& P, std::size_t grains,
                    const std::vector<int>& grain_block_owner, const std::vector<char>& shared);

  WorkSplit split_;
  std::vector<ThreadPlan> plan_;
  std::vector<std::size_t> placed_key_;  // the list, team and split plan_ was placed for
  long placements_ = 0;
  double placement_seconds_ = 0;
  std::vector<GatherLead> lead_;        // per grain
  std::vector<int> lead_grain_;         // per slot (thread t's slots: plan_[t].leads)
  std::vector<PartialSum> lead_sum_;    // per slot
  // Step counters each thread raises after its drift, its pairs and its step (one line each).
  std::vector<Signal> drifted_, pairs_done_, finished_;
  Signal started_;
  long epoch_ = 0;
  std::vector<ThreadTimes> thread_times_;
};

}  // namespace qg::md
