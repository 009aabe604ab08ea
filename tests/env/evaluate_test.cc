// Tests for env/evaluate.h: metric definitions and thread independence.
#include "env/evaluate.h"

#include <cmath>

#include "env/seeds.h"
#include "gtest/gtest.h"

namespace crowdrl::env {
namespace {

TEST(SummarizeEpisodesTest, MetricsFollowThePaperDefinitions) {
  EpisodeSummary success;
  success.outcome = Outcome::kReachGoal;
  success.steps = 40;
  success.nav_time = 9.75;
  success.path_length = 12.0;
  success.intrusion_steps = 4;
  success.intrusion_dist_sum = 4 * 0.5;
  EpisodeSummary success2 = success;
  success2.nav_time = 10.25;
  success2.path_length = 14.0;
  success2.intrusion_steps = 0;
  success2.intrusion_dist_sum = 0.0;
  EpisodeSummary collision;
  collision.outcome = Outcome::kCollision;
  collision.steps = 10;
  collision.path_length = 100.0;  // not a success: not in PL
  collision.intrusion_steps = 5;
  collision.intrusion_dist_sum = 5 * 0.2;
  EpisodeSummary timeout;
  timeout.outcome = Outcome::kTimeout;
  timeout.steps = 197;
  const EvalMetrics m = SummarizeEpisodes({success, success2, collision, timeout});
  EXPECT_EQ(m.episodes, 4);
  EXPECT_DOUBLE_EQ(m.success_rate, 0.5);
  EXPECT_DOUBLE_EQ(m.collision_rate, 0.25);
  EXPECT_DOUBLE_EQ(m.timeout_rate, 0.25);
  EXPECT_DOUBLE_EQ(m.nav_time, 10.0);
  EXPECT_DOUBLE_EQ(m.path_length, 13.0);
  // ITR: mean over episodes of intrusion steps / steps.
  EXPECT_DOUBLE_EQ(m.intrusion_ratio, (4.0 / 40 + 0.0 + 5.0 / 10 + 0.0) / 4);
  // SD: pooled over the 9 intrusion steps.
  EXPECT_DOUBLE_EQ(m.social_distance, (2.0 + 1.0) / 9);
}

TEST(SummarizeEpisodesTest, NoSuccessesGiveNaNTimes) {
  EpisodeSummary c;
  c.outcome = Outcome::kCollision;
  c.steps = 3;
  const EvalMetrics m = SummarizeEpisodes({c});
  EXPECT_TRUE(std::isnan(m.nav_time));
  EXPECT_TRUE(std::isnan(m.social_distance));
  EXPECT_EQ(SummarizeEpisodes({}).episodes, 0);
}

TEST(RunEpisodesTest, ResultsDoNotDependOnThreadCount) {
  EnvParams p;
  const auto seeds = EvaluationSeeds("crowdrl", 24);
  ASSERT_TRUE(seeds.ok());
  RobotPolicyFactory orca = [] { return std::make_unique<OrcaRobotPolicy>(); };
  EvalOptions one, three;
  one.threads = 1;
  three.threads = 3;
  int progress_calls = 0;
  one.progress = [&](int, int total) {
    ++progress_calls;
    EXPECT_EQ(total, 24);
  };
  const auto a = RunEpisodes(p, RewardParams{}, *seeds, orca, one);
  const auto b = RunEpisodes(p, RewardParams{}, *seeds, orca, three);
  EXPECT_EQ(progress_calls, 24);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].seed, (*seeds)[i]);
    EXPECT_EQ(a[i].seed, b[i].seed);
    EXPECT_EQ(a[i].outcome, b[i].outcome);
    EXPECT_EQ(a[i].steps, b[i].steps);
    EXPECT_EQ(a[i].episode_return, b[i].episode_return);
    EXPECT_EQ(a[i].intrusion_steps, b[i].intrusion_steps);
  }
  const EvalMetrics m = SummarizeEpisodes(a);
  EXPECT_NEAR(m.success_rate + m.collision_rate + m.timeout_rate, 1.0, 1e-12);
  EXPECT_GT(m.success_rate, 0.0);
}

}  // namespace
}  // namespace crowdrl::env
