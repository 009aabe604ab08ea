// Return scaling, as baselines' VecNormalize(ob=False, ret=True) does it:
// every env stream keeps a running discounted return
//   G <- gamma G + r     (G <- 0 after the step that ends an episode),
// a running variance of all streams' G is updated with each step's values,
// and the reward fed to PPO is r / sqrt(var + eps), clipped to [-clip, clip].
// Only the scale changes (the return is not centred), so the sign and the
// ordering of rewards are kept. The learner applies it to every accepted
// chunk in the order the chunks of one stream were produced; the statistics
// travel in checkpoints, the per-stream G restart from 0 with a new lease.
// Torch-free, so the arithmetic is testable against hand-computed values.
#ifndef CROWDRL_LEARNER_RETURN_SCALER_H_
#define CROWDRL_LEARNER_RETURN_SCALER_H_

#include <cstddef>
#include <cstdint>
#include <map>
#include <utility>

namespace crowdrl::learner {

// Mean and (population) variance of a stream of batches, merged with Chan et
// al.'s parallel formula; starts like baselines' RunningMeanStd (mean 0,
// var 1, count 1e-4), so the first batch dominates at once.
struct RunningMeanStd {
  double mean = 0.0;
  double var = 1.0;
  double count = 1e-4;
  void Update(const double* x, int64_t n);
};

class ReturnScaler {
 public:
  ReturnScaler(double gamma, double clip, double epsilon = 1e-8)
      : gamma_(gamma), clip_(clip), epsilon_(epsilon) {}

  // rewards and dones are [steps, envs], time-major (row t * envs + e);
  // column e belongs to stream (stream, e). Scales rewards in place.
  void Scale(float* rewards, const float* dones, int64_t steps, int64_t envs,
             uint64_t stream);

  const RunningMeanStd& stats() const { return stats_; }
  void set_stats(const RunningMeanStd& s) { stats_ = s; }
  // Streams with a running return (bounded: streams idle for a while drop).
  size_t streams() const { return returns_.size(); }

 private:
  struct StreamReturn {
    double value = 0.0;
    int64_t touched = 0;  // scale_calls_ at the last use
  };
  double gamma_, clip_, epsilon_;
  RunningMeanStd stats_;
  std::map<std::pair<uint64_t, int64_t>, StreamReturn> returns_;
  int64_t scale_calls_ = 0;
};

}  // namespace crowdrl::learner

#endif  // CROWDRL_LEARNER_RETURN_SCALER_H_
