// Best-checkpoint selection (checkpoint.best_window): the moving average of
// the last `window` finished training episodes' returns, and the highest one
// seen. The paper tests "the model achieving the highest average reward";
// CrowdNav++ logs the mean of its last 100 episodes. Torch-free.
#ifndef CROWDRL_LEARNER_BEST_TRACKER_H_
#define CROWDRL_LEARNER_BEST_TRACKER_H_

#include <cstdint>
#include <deque>
#include <limits>

namespace crowdrl::learner {

// What best.pt is ranked by when validation is on.
struct ValidationScore {
  double success_rate = 0.0;
  double mean_return = 0.0;
};
// Higher success rate first; equal rates go to the higher mean return.
bool BetterValidation(const ValidationScore& a, const ValidationScore& b);

class BestTracker {
 public:
  explicit BestTracker(int window) : window_(window) {}

  // Adds one finished episode's return (unscaled).
  void Add(double episode_return);
  // True when the window is full and its mean beats every earlier full
  // window (and the restored best); then best() is that mean.
  bool TakeImprovement();

  int window() const { return window_; }
  bool full() const {
    return window_ > 0 && static_cast<int>(returns_.size()) == window_;
  }
  double mean() const;  // of the window so far (NaN when empty)
  double best() const { return best_; }
  // A best kept from before a resume (best.json).
  void RestoreBest(double best) { best_ = best; }

 private:
  int window_;
  std::deque<double> returns_;
  double sum_ = 0.0;
  double best_ = -std::numeric_limits<double>::infinity();
};

}  // namespace crowdrl::learner

#endif  // CROWDRL_LEARNER_BEST_TRACKER_H_
