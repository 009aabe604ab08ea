// Evaluation over test cases with the metrics of the paper (Section 4.2) and
// CrowdNav++'s test code, except where the reference doc says we do not copy
// a CrowdNav++ bug (path length over successes only):
//   SR / collision / timeout rates (sum to 1);
//   NT: mean navigation time of successes (s);
//   PL: mean path length of successes (m);
//   ITR: per-episode % of steps with a ground-truth intrusion, averaged;
//   SD: mean over all intrusion steps of the closest intruded distance (m).
// Episodes run in parallel threads; results are indexed by case, so they do
// not depend on the thread count.
#ifndef CROWDRL_ENV_EVALUATE_H_
#define CROWDRL_ENV_EVALUATE_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "env/crowd_env.h"
#include "env/robot_policy.h"

namespace crowdrl::env {

struct EvalMetrics {
  int episodes = 0;
  double success_rate = 0.0;    // in [0, 1]
  double collision_rate = 0.0;  // in [0, 1]
  double timeout_rate = 0.0;    // in [0, 1]
  double nav_time = 0.0;        // s, mean over successes (NaN if none)
  double path_length = 0.0;     // m, mean over successes (NaN if none)
  double intrusion_ratio = 0.0;   // in [0, 1], ITR
  double social_distance = 0.0;   // m, SD (NaN without intrusions)
  double mean_return = 0.0;
};

// Aggregates finished episodes into the metrics above.
EvalMetrics SummarizeEpisodes(const std::vector<EpisodeSummary>& episodes);

struct EvalOptions {
  int threads = 1;  // >= 1
  // Called after each finished episode with (done, total), from any thread.
  std::function<void(int, int)> progress;
};

using RobotPolicyFactory = std::function<std::unique_ptr<RobotPolicy>()>;

// Runs one episode per seed (env.intrusion_metrics forced on) and returns the
// summaries in seed order.
std::vector<EpisodeSummary> RunEpisodes(const EnvParams& params,
                                        const RewardParams& reward,
                                        const std::vector<uint32_t>& seeds,
                                        const RobotPolicyFactory& make_policy,
                                        const EvalOptions& options);

}  // namespace crowdrl::env

#endif  // CROWDRL_ENV_EVALUATE_H_
