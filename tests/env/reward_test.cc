// Tests for env/reward.h: every term against hand-computed values, and the
// way each reward kind combines them.
#include "env/reward.h"

#include <cmath>

#include "gtest/gtest.h"

namespace crowdrl::env {
namespace {

TEST(RewardTermsTest, RiskFieldSumsSpeedWeightedGaussians) {
  const double speeds[] = {1.0, 0.5};
  const double dists[] = {0.0, 2.0};
  // 1 * e^0 + 0.5 * e^(-4 / (2 * 4)) with sigma = 2.
  EXPECT_DOUBLE_EQ(RiskField(speeds, dists, 2, 2.0), 1.0 + 0.5 * std::exp(-0.5));
  EXPECT_DOUBLE_EQ(RiskField(speeds, dists, 0, 2.0), 0.0);
}

TEST(RewardTermsTest, PotentialRewardsProgress) {
  EXPECT_DOUBLE_EQ(PotentialTerm(2.0, 10.0, 9.75), 0.5);
  EXPECT_DOUBLE_EQ(PotentialTerm(1.5, 5.0, 5.5), -0.75);
}

TEST(RewardTermsTest, PredictionPenaltyHalvesPerStep) {
  // CrowdNav++: -20 / 2^(k+1) = -5, -2.5, -1.25, -0.625, -0.3125.
  EXPECT_DOUBLE_EQ(PredictionTerm(-20.0, 1, 1), -5.0);
  EXPECT_DOUBLE_EQ(PredictionTerm(-20.0, 2, 1), -2.5);
  EXPECT_DOUBLE_EQ(PredictionTerm(-20.0, 5, 1), -0.3125);
  EXPECT_DOUBLE_EQ(PredictionTerm(-20.0, 0, 1), 0.0);
  // Paper Eq. 5: r_col / 2^k.
  EXPECT_DOUBLE_EQ(PredictionTerm(-8.0, 3, 0), -1.0);
}

TEST(RewardTermsTest, DangerTermsMatchFormulas) {
  // (0.1 - 0.25) * 10 * 0.25
  EXPECT_DOUBLE_EQ(CrowdNavDangerTerm(0.1, 0.25, 10.0, 0.25), -0.375);
  // -2.5 * exp(-0.2^2 / (2 * 0.2^2)) = -2.5 e^-0.5
  EXPECT_DOUBLE_EQ(TgrfDangerTerm(0.2, -2.5, 0.0, 0.2), -2.5 * std::exp(-0.5));
  // -(C/2) * exp(1 - 0.1 * 0.2) with C = 3
  EXPECT_DOUBLE_EQ(AdaptiveDiscTerm(3.0, 0.5, 0.1, 0.2), -1.5 * std::exp(0.98));
}

TEST(RewardTermsTest, AdaptiveCollisionScalesWithRiskAndHonoursFloor) {
  EXPECT_DOUBLE_EQ(AdaptiveCollisionTerm(2.5, -10.0, 0.0), -25.0);
  EXPECT_DOUBLE_EQ(AdaptiveCollisionTerm(0.0, -10.0, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(AdaptiveCollisionTerm(0.0, -10.0, -10.0), -10.0);
  EXPECT_DOUBLE_EQ(AdaptiveCollisionTerm(2.5, -10.0, -10.0), -25.0);
}

RewardInput Free() {
  RewardInput in;
  in.d_min = 1.0;
  in.d_goal = 9.0;
  in.potential = 9.25;
  in.time_step = 0.25;
  return in;
}

TEST(ComputeRewardTest, CrowdNavPotentialStepAddsPrediction) {
  RewardParams p;
  RewardInput in = Free();
  in.pred_k = 2;
  const RewardResult r = ComputeReward(p, in);
  EXPECT_EQ(r.outcome, Outcome::kNothing);
  EXPECT_TRUE(r.potential_updated);
  EXPECT_DOUBLE_EQ(r.terms.pot, 0.5);
  EXPECT_DOUBLE_EQ(r.terms.pred, -2.5);
  EXPECT_DOUBLE_EQ(r.terms.total(), -2.0);
}

TEST(ComputeRewardTest, CrowdNavDangerReplacesPotential) {
  RewardParams p;
  RewardInput in = Free();
  in.d_min = 0.05;
  const RewardResult r = ComputeReward(p, in);
  EXPECT_EQ(r.outcome, Outcome::kDanger);
  EXPECT_FALSE(r.potential_updated);
  EXPECT_DOUBLE_EQ(r.terms.pot, 0.0);
  EXPECT_DOUBLE_EQ(r.terms.disc, (0.05 - 0.25) * 10 * 0.25);
}

TEST(ComputeRewardTest, OutcomePriorityIsTimeoutCollisionGoal) {
  RewardParams p;
  RewardInput in = Free();
  in.timeout = in.collision = in.reached_goal = true;
  EXPECT_EQ(ComputeReward(p, in).outcome, Outcome::kTimeout);
  EXPECT_DOUBLE_EQ(ComputeReward(p, in).terms.total(), 0.0);
  in.timeout = false;
  EXPECT_EQ(ComputeReward(p, in).outcome, Outcome::kCollision);
  EXPECT_DOUBLE_EQ(ComputeReward(p, in).terms.collision, -20.0);
  in.collision = false;
  EXPECT_EQ(ComputeReward(p, in).outcome, Outcome::kReachGoal);
  EXPECT_DOUBLE_EQ(ComputeReward(p, in).terms.goal, 10.0);
}

TEST(ComputeRewardTest, CrowdNavAddsPredictionOnTerminalStepsAdaptiveDoesNot) {
  RewardParams p;
  RewardInput in = Free();
  in.collision = true;
  in.pred_k = 1;
  in.risk = 2.0;
  EXPECT_DOUBLE_EQ(ComputeReward(p, in).terms.total(), -25.0);
  p.kind = RewardKind::kAdaptive;
  const RewardResult r = ComputeReward(p, in);
  EXPECT_DOUBLE_EQ(r.terms.collision, -20.0);  // -10 * C
  EXPECT_DOUBLE_EQ(r.terms.pred, 0.0);
}

TEST(ComputeRewardTest, TgrfUsesGaussianZoneAndOwnWeights) {
  RewardParams p;
  p.kind = RewardKind::kTgrf;
  RewardInput in = Free();
  in.d_min = 0.4;  // inside TGRF's 0.5 m zone, outside CrowdNav++'s 0.25 m
  in.pred_k = 1;
  const RewardResult r = ComputeReward(p, in);
  EXPECT_EQ(r.outcome, Outcome::kDanger);
  EXPECT_DOUBLE_EQ(r.terms.disc, -2.5 * std::exp(-0.16 / 0.08));
  EXPECT_DOUBLE_EQ(r.terms.pred, -10.0 / 4.0);
  in.d_min = 1.0;
  EXPECT_DOUBLE_EQ(ComputeReward(p, in).terms.pot, 1.5 * 0.25);
  in.collision = true;
  EXPECT_DOUBLE_EQ(ComputeReward(p, in).terms.collision, -10.0);
}

TEST(ComputeRewardTest, AdaptiveConfinedZoneUsesDecayAndRiskScaledPrediction) {
  RewardParams p;
  p.kind = RewardKind::kAdaptive;
  RewardInput in = Free();
  in.d_min = 0.1;
  in.risk = 3.0;
  in.pred_k = 1;
  const RewardResult r = ComputeReward(p, in);
  EXPECT_EQ(r.outcome, Outcome::kDanger);
  EXPECT_DOUBLE_EQ(r.terms.disc, -1.5 * std::exp(1.0 - 0.1 * 0.1));
  EXPECT_DOUBLE_EQ(r.terms.pred, -30.0 / 2.0);  // r_col / 2^k, k = 1
  EXPECT_DOUBLE_EQ(r.terms.pot, 0.0);
  p.adaptive.pred_mode = AdaptivePredMode::kCrowdNav;
  EXPECT_DOUBLE_EQ(ComputeReward(p, in).terms.pred, -5.0);
  in.d_min = 1.0;
  const RewardResult free_step = ComputeReward(p, in);
  EXPECT_EQ(free_step.outcome, Outcome::kNothing);
  EXPECT_DOUBLE_EQ(free_step.terms.pot, 0.5);
}

}  // namespace
}  // namespace crowdrl::env
