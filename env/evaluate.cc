#include "env/evaluate.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <thread>

namespace crowdrl::env {

EvalMetrics SummarizeEpisodes(const std::vector<EpisodeSummary>& episodes) {
  EvalMetrics m;
  m.episodes = static_cast<int>(episodes.size());
  if (episodes.empty()) return m;
  int successes = 0, collisions = 0, timeouts = 0, intrusion_steps = 0;
  double nav_time = 0.0, path_length = 0.0, itr = 0.0, sd_sum = 0.0, ret = 0.0;
  for (const EpisodeSummary& e : episodes) {
    switch (e.outcome) {
      case Outcome::kReachGoal:
        ++successes;
        nav_time += e.nav_time;
        path_length += e.path_length;
        break;
      case Outcome::kCollision: ++collisions; break;
      default: ++timeouts; break;
    }
    if (e.steps > 0) itr += static_cast<double>(e.intrusion_steps) / e.steps;
    intrusion_steps += e.intrusion_steps;
    sd_sum += e.intrusion_dist_sum;
    ret += e.episode_return;
  }
  const double n = static_cast<double>(episodes.size());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  m.success_rate = successes / n;
  m.collision_rate = collisions / n;
  m.timeout_rate = timeouts / n;
  m.nav_time = successes > 0 ? nav_time / successes : nan;
  m.path_length = successes > 0 ? path_length / successes : nan;
  m.intrusion_ratio = itr / n;
  m.social_distance = intrusion_steps > 0 ? sd_sum / intrusion_steps : nan;
  m.mean_return = ret / n;
  return m;
}

std::vector<EpisodeSummary> RunEpisodes(const EnvParams& params,
                                        const RewardParams& reward,
                                        const std::vector<uint32_t>& seeds,
                                        const RobotPolicyFactory& make_policy,
                                        const EvalOptions& options) {
  EnvParams eval_params = params;
  eval_params.intrusion_metrics = true;
  const int total = static_cast<int>(seeds.size());
  std::vector<EpisodeSummary> out(total);
  std::atomic<int> next{0};
  std::atomic<int> finished{0};
  // The longest possible episode bounds every loop below.
  const int max_steps =
      static_cast<int>(std::ceil(params.time_limit / params.time_step)) + 1;
  auto worker = [&]() {
    CrowdEnv env(eval_params, reward);
    std::unique_ptr<RobotPolicy> policy = make_policy();
    for (int i = next.fetch_add(1); i < total; i = next.fetch_add(1)) {
      env.Reset(seeds[i]);
      policy->Reset(env);
      for (int step = 0; step < max_steps && !env.done(); ++step) {
        env.Step(policy->Act(env));
      }
      out[i] = env.episode();
      const int done = finished.fetch_add(1) + 1;
      if (options.progress) options.progress(done, total);
    }
  };
  const int threads = std::max(1, std::min(options.threads, total));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  return out;
}

}  // namespace crowdrl::env
