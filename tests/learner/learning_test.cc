// Learning check (CTest label "slow"): PPO on the lite policy learns an easy
// crowd scenario. An in-test loop over the env batch trains; the success
// rate on held-out test seeds must rise from near 0 to >= 0.8 within a bounded
// number of updates. Progress is printed so the numbers can be quoted.
#include <chrono>
#include <cstdio>

#include "config/config.h"
#include "config/env_params.h"
#include "env/evaluate.h"
#include "env/seeds.h"
#include "gtest/gtest.h"
#include "learner/local_trainer.h"
#include "policy/allocator.h"
#include "policy/learned_robot_policy.h"

namespace crowdrl::learner {
namespace {

double SuccessRate(LocalTrainer& trainer, const std::vector<uint32_t>& seeds) {
  env::RobotPolicyFactory factory = [&trainer]() {
    return std::make_unique<policy::LearnedRobotPolicy>(trainer.ppo().net());
  };
  env::EvalOptions options;
  options.threads = 1;
  const v1::RunConfig& c = trainer.config();
  const auto episodes = env::RunEpisodes(ToEnvParams(c.env()), ToRewardParams(c.reward()),
                                         seeds, factory, options);
  trainer.ppo().net()->train();
  return env::SummarizeEpisodes(episodes).success_rate;
}

TEST(LearningTest, LitePolicyLearnsToReachTheGoalPastAHuman) {
  policy::TuneAllocatorForTorch();
  // Easy scenario: one human; a larger learning rate than the paper's 4e-5 so
  // the check ends in minutes.
  auto config = LoadRunConfig("", {"env.human_num=1", "ppo.lr=3e-4", "seed=1"});
  ASSERT_TRUE(config.ok()) << config.status();
  auto trainer = LocalTrainer::Create(*config);
  ASSERT_TRUE(trainer.ok()) << trainer.status();
  // Validation cases (425 + k): a check, but never one made on the test cases.
  const auto seeds = env::EvaluationSeeds("crowdrl", 100, env::kValidationSeedBase);
  ASSERT_TRUE(seeds.ok());

  const double initial = SuccessRate(**trainer, *seeds);
  std::printf("updates 0, env steps 0: success rate %.2f\n", initial);
  EXPECT_LE(initial, 0.2);

  constexpr int kMaxUpdates = 600;       // 288,000 env steps
  constexpr double kMaxSeconds = 1500;   // and 25 minutes of wall time
  const auto start = std::chrono::steady_clock::now();
  double rate = initial;
  for (int u = 1; u <= kMaxUpdates; ++u) {
    (*trainer)->Iterate();
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (u % 25 == 0 || elapsed > kMaxSeconds) {
      rate = SuccessRate(**trainer, *seeds);
      std::printf("updates %d, env steps %lld, %.0f s: success rate %.2f\n", u,
                  static_cast<long long>((*trainer)->counters().env_steps), elapsed, rate);
      std::fflush(stdout);
      if (rate >= 0.8 || elapsed > kMaxSeconds) break;
    }
  }
  EXPECT_GE(rate, 0.8);
}

}  // namespace
}  // namespace crowdrl::learner
