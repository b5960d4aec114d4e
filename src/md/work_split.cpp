#include "quasigran/md/work_split.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace qg::md {

namespace {

// No thread's share falls below this fraction of an equal share: a thread that got almost
// nothing in one window would be timed on too little work to be judged the next.
constexpr double kMinShareOfEqual = 0.2;

}  // namespace

void WorkSplit::resize(int threads, std::size_t blocks) {
  const auto T = static_cast<std::size_t>(std::max(threads, 1));
  const bool new_team = share_.size() != T;
  if (new_team) {
    share_.assign(T, 1.0 / static_cast<double>(T));
    slot_.assign(T, Slot{});
    steps_ = 0;
  }
  if (new_team || blocks != blocks_) {
    blocks_ = blocks;
    place_bounds();
  }
}

void WorkSplit::set_shares(const std::vector<double>& shares) {
  if (shares.size() != share_.size()) return;
  const double sum = std::accumulate(shares.begin(), shares.end(), 0.0);
  if (!(sum > 0)) return;
  for (std::size_t t = 0; t < share_.size(); ++t) share_[t] = std::max(shares[t], 0.0) / sum;
  place_bounds();
}

void WorkSplit::place_bounds() {
  const std::size_t T = share_.size();
  bound_.assign(T + 1, 0);
  double cumulative = 0;
  for (std::size_t t = 0; t < T; ++t) {
    cumulative += share_[t];
    bound_[t + 1] = std::min(blocks_, static_cast<std::size_t>(std::llround(cumulative * static_cast<double>(blocks_))));
    bound_[t + 1] = std::max(bound_[t + 1], bound_[t]);
  }
  bound_[T] = blocks_;
}

WorkSplit::Range WorkSplit::range(int t, int team) const {
  if (team == threads()) return {bound_[t], bound_[t + 1]};
  const std::size_t T = static_cast<std::size_t>(team), k = static_cast<std::size_t>(t);
  return {blocks_ * k / T, blocks_ * (k + 1) / T};
}

void WorkSplit::end_step(int window) {
  const std::size_t T = share_.size();
  for (std::size_t t = 0; t < T; ++t) slot_[t].blocks += static_cast<double>(bound_[t + 1] - bound_[t]);
  if (++steps_ < window || T < 2) return;
  steps_ = 0;
  // Speed = blocks per second over the window; a thread timed on nothing keeps its share.
  std::vector<double> speed(T, 0.0);
  double total = 0;
  bool measured = true;
  for (std::size_t t = 0; t < T; ++t) {
    if (slot_[t].blocks <= 0 || slot_[t].seconds <= 0) measured = false;
    else speed[t] = slot_[t].blocks / slot_[t].seconds;
    total += speed[t];
    slot_[t] = Slot{};
  }
  if (!measured || !(total > 0)) return;
  // Halfway: one noisy window (an interrupt, a descheduled vCPU) cannot swing the split.
  for (std::size_t t = 0; t < T; ++t) share_[t] = 0.5 * share_[t] + 0.5 * speed[t] / total;
  apply_floor();
  place_bounds();
}

void WorkSplit::apply_floor() {
  // Shares below the floor are raised to it and the others scaled down to make room, until
  // none is below (each pass fixes at least one more share, so at most T passes).
  const double floor = kMinShareOfEqual / static_cast<double>(share_.size());
  for (std::size_t pass = 0; pass < share_.size(); ++pass) {
    double fixed = 0, free = 0;
    for (double s : share_) {
      if (s <= floor) fixed += floor;
      else free += s;
    }
    if (free <= 0) return;
    const double scale = (1 - fixed) / free;
    bool below = false;
    for (double& s : share_) {
      s = s <= floor ? floor : s * scale;
      below = below || s < floor;
    }
    if (!below) return;
  }
}

}  // namespace qg::md
