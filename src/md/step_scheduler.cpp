// md::StepScheduler: the work split, the threads' plans, their step counters and timers.
#include "quasigran/md/step_scheduler.hpp"

#include "engine_detail.hpp"

#include <algorithm>

namespace qg::md {

using namespace detail;

void StepScheduler::prepare(int threads, const PairList& P, std::size_t grains, long list_id) {
  const auto team = static_cast<std::size_t>(threads);
  if (thread_times_.size() < team) {
    thread_times_.resize(team);
    drifted_ = std::vector<Signal>(team);
    pairs_done_ = std::vector<Signal>(team);
    finished_ = std::vector<Signal>(team);
  }
  split_.resize(threads, chunk_count(P.size()));
  place(threads, P, grains, list_id);
}

bool StepScheduler::reached(const std::vector<Signal>& signal, int t, int team) const {
  for (int u = 0; u < team; ++u)
    if (u != t && signal[static_cast<std::size_t>(u)].epoch.load(std::memory_order_acquire) < epoch_) return false;
  return true;
}

double StepScheduler::wait_all(const std::vector<Signal>& signal, int t, int team) const {
  const double start = now();
  for (int u = 0; u < team; ++u)
    if (u != t) spin_until(signal[static_cast<std::size_t>(u)].epoch, epoch_);
  return now() - start;
}

double StepScheduler::wait_released(long epoch) const {
  const double start = now();
  spin_until(started_.epoch, epoch);
  return now() - start;
}

void StepScheduler::end_step() { split_.end_step(kBalanceWindow); }

std::size_t StepScheduler::grain_block_at(std::size_t pair_block, const PairList& P, std::size_t grains) const {
  const std::size_t first = pair_block * kChunk;  // in (i, j) order: the block's smallest i
  if (first >= P.size()) return chunk_count(grains, kGrainChunk);
  const auto i = static_cast<std::size_t>(P.i[P.by_ij.empty() ? first : static_cast<std::size_t>(P.by_ij[first])]);
  return (i + kGrainChunk / 2) / kGrainChunk;
}

WorkSplit::Range StepScheduler::grain_range(int t, int team, const PairList& P, std::size_t grains) const {
  // Every grain has an owner, with or without pairs.
  const WorkSplit::Range pairs = split_.range(t, team);
  return {t == 0 ? 0 : grain_block_at(pairs.begin, P, grains),
          t + 1 == team ? chunk_count(grains, kGrainChunk) : grain_block_at(pairs.end, P, grains)};
}

void StepScheduler::place(int team, const PairList& P, std::size_t grains, long list_id) {
  // Placed for this list and split already? (Checked every step: no allocation.)
  bool same = placed_key_.size() == static_cast<std::size_t>(team) + 2 &&
              placed_key_[0] == static_cast<std::size_t>(list_id) && placed_key_[1] == static_cast<std::size_t>(team);
  for (int t = 0; same && t < team; ++t) same = placed_key_[static_cast<std::size_t>(t) + 2] == split_.range(t, team).end;
  if (same) return;
  const double start = now();
  placed_key_.assign({static_cast<std::size_t>(list_id), static_cast<std::size_t>(team)});
  for (int t = 0; t < team; ++t) placed_key_.push_back(split_.range(t, team).end);
  // Owners by block, looked up (this runs while the other threads wait).
  std::vector<int> pair_block_owner(chunk_count(P.size()), 0), grain_block_owner(chunk_count(grains, kGrainChunk), 0);
  for (int t = 0; t < team; ++t) {
    const WorkSplit::Range pairs = split_.range(t, team), own = grain_range(t, team, P, grains);
    std::fill(pair_block_owner.begin() + static_cast<long>(pairs.begin), pair_block_owner.begin() + static_cast<long>(pairs.end), t);
    std::fill(grain_block_owner.begin() + static_cast<long>(own.begin), grain_block_owner.begin() + static_cast<long>(own.end), t);
  }
  std::vector<char> shared(grains, 0);
  const std::vector<std::vector<int>> leads_of = place_leads(team, P, grains, pair_block_owner, grain_block_owner, shared);
  lead_grain_.clear();
  plan_.assign(static_cast<std::size_t>(team), ThreadPlan{});
  for (int t = 0; t < team; ++t) {
    ThreadPlan& plan = plan_[static_cast<std::size_t>(t)];
    plan.leads.begin = lead_grain_.size();
    for (const int k : leads_of[static_cast<std::size_t>(t)]) {
      lead_[static_cast<std::size_t>(k)].slot = static_cast<int>(lead_grain_.size());
      lead_grain_.push_back(k);
    }
    plan.leads.end = lead_grain_.size();
    place_blocks(t, team, P, grains, grain_block_owner, shared);
  }
  lead_sum_.resize(lead_grain_.size());
  ++placements_;
  placement_seconds_ += now() - start;
}

std::vector<std::vector<int>> StepScheduler::place_leads(int team, const PairList& P, std::size_t grains,
                                                         const std::vector<int>& pair_block_owner,
                                                         const std::vector<int>& grain_block_owner,
                                                         std::vector<char>& shared) {
  const auto pair_owner = [&](int entry) { return pair_block_owner[static_cast<std::size_t>(entry >> 1) / kChunk]; };
  // Grains with a pair of another thread (their gather waits for it), and the leading runs.
  lead_.assign(grains, GatherLead{});
  std::vector<std::vector<int>> leads_of(static_cast<std::size_t>(team));
  for (std::size_t k = 0; k < grains; ++k) {
    const int b = P.first[k], e = P.first[k + 1], own = grain_block_owner[k / kGrainChunk];
    for (int q = b; q < e; ++q) shared[k] |= pair_owner(P.entry[q]) != own;
    if (b == e || pair_owner(P.entry[b]) == own) continue;
    const int u = pair_owner(P.entry[b]);
    int q = b;
    while (q < e && pair_owner(P.entry[q]) == u) ++q;
    lead_[k].count = q - b;
    leads_of[static_cast<std::size_t>(u)].push_back(static_cast<int>(k));
  }
  return leads_of;
}

void StepScheduler::place_blocks(int t, int team, const PairList& P, std::size_t grains,
                                 const std::vector<int>& grain_block_owner, const std::vector<char>& shared) {
  ThreadPlan& plan = plan_[static_cast<std::size_t>(t)];
  const auto grain_owner = [&](std::size_t k) { return grain_block_owner[k / kGrainChunk]; };
  // Pair blocks that read only this thread's grains first, the others after them.
  const WorkSplit::Range blocks = split_.range(t, team), own = grain_range(t, team, P, grains);
  std::vector<std::size_t> later;
  for (std::size_t c = blocks.begin; c < blocks.end; ++c) {
    bool foreign = false;
    for (std::size_t p = c * kChunk; p < std::min(P.size(), (c + 1) * kChunk); ++p)
      for (const int k : {P.i[p], P.j[p]})
        if (grain_owner(static_cast<std::size_t>(k)) != t) {
          foreign = true;
          plan.foreign_grains.push_back(k);
        }
    (foreign ? later : plan.pair_blocks).push_back(c);
  }
  plan.own_pair_blocks = plan.pair_blocks.size();
  plan.pair_blocks.insert(plan.pair_blocks.end(), later.begin(), later.end());
  std::sort(plan.foreign_grains.begin(), plan.foreign_grains.end());
  plan.foreign_grains.erase(std::unique(plan.foreign_grains.begin(), plan.foreign_grains.end()), plan.foreign_grains.end());
  // Grain blocks whose pairs are all this thread's first.
  later.clear();
  for (std::size_t c = own.begin; c < own.end; ++c) {
    bool waits = false;
    for (std::size_t k = c * kGrainChunk; k < std::min(grains, (c + 1) * kGrainChunk); ++k) waits |= shared[k] != 0;
    (waits ? later : plan.grain_blocks).push_back(c);
  }
  plan.own_grain_blocks = plan.grain_blocks.size();
  plan.grain_blocks.insert(plan.grain_blocks.end(), later.begin(), later.end());
}

std::vector<StepScheduler::PlanSummary> StepScheduler::plan_summary() const {
  std::vector<PlanSummary> out;
  for (const ThreadPlan& p : plan_)
    out.push_back({p.pair_blocks.size(), p.own_pair_blocks, p.grain_blocks.size(), p.own_grain_blocks,
                   p.foreign_grains.size(), p.leads.end - p.leads.begin});
  return out;
}

void StepScheduler::sum_leads(int t, const PairList& P, const std::vector<double>& radii) {
  const WorkSplit::Range slots = plan_[static_cast<std::size_t>(t)].leads;
  for (std::size_t s = slots.begin; s < slots.end; ++s) {
    const auto k = static_cast<std::size_t>(lead_grain_[s]);
    PartialSum sum;
    add_entries(P, P.first[k], P.first[k] + lead_[k].count, radii[k], sum.force, sum.torque);
    lead_sum_[s] = sum;
  }
}

}  // namespace qg::md
