#include "learner/best_tracker.h"

#include <cmath>
#include <numeric>

namespace crowdrl::learner {

void BestTracker::Add(double episode_return) {
  if (window_ <= 0) return;
  returns_.push_back(episode_return);
  if (static_cast<int>(returns_.size()) > window_) returns_.pop_front();
  // Summed afresh (the window is small): no drift from add/subtract.
  sum_ = std::accumulate(returns_.begin(), returns_.end(), 0.0);
}

double BestTracker::mean() const {
  return returns_.empty() ? std::nan("")
                          : sum_ / static_cast<double>(returns_.size());
}

bool BestTracker::TakeImprovement() {
  if (!full()) return false;
  const double m = mean();
  if (!(m > best_)) return false;
  best_ = m;
  return true;
}

bool BetterValidation(const ValidationScore& a, const ValidationScore& b) {
  if (a.success_rate != b.success_rate) return a.success_rate > b.success_rate;
  return a.mean_return > b.mean_return;
}

}  // namespace crowdrl::learner
