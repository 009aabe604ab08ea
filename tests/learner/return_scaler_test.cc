// Return scaling (VecNormalize's ret=True) and best-checkpoint selection,
// against values worked out by hand.
#include "learner/return_scaler.h"

#include <cmath>
#include <vector>

#include "gtest/gtest.h"
#include "learner/best_tracker.h"

namespace crowdrl::learner {
namespace {

TEST(RunningMeanStdTest, MergesBatchesLikeOnePass) {
  RunningMeanStd s;
  s.count = 0.0;  // no prior: the plain mean / population variance
  s.var = 0.0;
  const double a[] = {1.0, 2.0, 3.0};
  const double b[] = {10.0};
  s.Update(a, 3);
  EXPECT_DOUBLE_EQ(s.mean, 2.0);
  EXPECT_NEAR(s.var, 2.0 / 3.0, 1e-12);
  s.Update(b, 1);
  // {1, 2, 3, 10}: mean 4, variance (9 + 4 + 1 + 36) / 4 = 12.5.
  EXPECT_DOUBLE_EQ(s.count, 4.0);
  EXPECT_NEAR(s.mean, 4.0, 1e-12);
  EXPECT_NEAR(s.var, 12.5, 1e-12);
}

TEST(ReturnScalerTest, MatchesHandComputedValues) {
  // gamma 0.9, two envs, two steps; env 1's episode ends at step 0.
  ReturnScaler scaler(/*gamma=*/0.9, /*clip=*/10.0);
  std::vector<float> rewards = {1.0f, -2.0f,  // t = 0
                                3.0f, 0.5f};  // t = 1
  const std::vector<float> dones = {0.0f, 1.0f, 0.0f, 0.0f};
  scaler.Scale(rewards.data(), dones.data(), 2, 2, /*stream=*/7);
  // t = 0: G = (1, -2), batch mean -0.5, variance 2.25; the prior (count
  // 1e-4) barely counts, so each reward is divided by ~1.5.
  EXPECT_NEAR(rewards[0], 1.0 / 1.5, 1e-4);
  EXPECT_NEAR(rewards[1], -2.0 / 1.5, 1e-4);
  // t = 1: G = (0.9 * 1 + 3, 0 + 0.5) = (3.9, 0.5) (env 1 restarted): batch
  // mean 2.2, variance 2.89; merged with (mean -0.5, variance 2.25, count 2):
  // mean 0.85, M2 = 4.5 + 5.78 + 2.7^2 * 2 * 2 / 4 = 17.57, variance 4.3925.
  EXPECT_NEAR(scaler.stats().mean, 0.85, 1e-4);
  EXPECT_NEAR(scaler.stats().var, 4.3925, 1e-4);
  EXPECT_NEAR(rewards[2], 3.0 / std::sqrt(4.3925), 1e-4);
  EXPECT_NEAR(rewards[3], 0.5 / std::sqrt(4.3925), 1e-4);
}

TEST(ReturnScalerTest, ClipsScaledRewards) {
  ReturnScaler scaler(0.99, /*clip=*/1.5);
  // One env: two returns, a small one and a large one x, have a standard
  // deviation of about x / 2, so x scales to about 2, beyond the clip.
  std::vector<float> rewards = {0.01f, 100.0f};
  const std::vector<float> dones = {0.0f, 0.0f};
  scaler.Scale(rewards.data(), dones.data(), 2, 1, 0);
  EXPECT_FLOAT_EQ(rewards[1], 1.5f);
  std::vector<float> negative = {-1e6f};
  const std::vector<float> no_done = {0.0f};
  scaler.Scale(negative.data(), no_done.data(), 1, 1, 0);
  EXPECT_FLOAT_EQ(negative[0], -1.5f);
}

TEST(ReturnScalerTest, StreamsContinueAcrossChunksAndStayApart) {
  const std::vector<float> r = {1.0f, 2.0f, 3.0f, 4.0f};
  const std::vector<float> d = {0.0f, 0.0f, 0.0f, 0.0f};
  // One chunk of four steps ...
  ReturnScaler whole(0.9, 10.0);
  std::vector<float> a = r;
  whole.Scale(a.data(), d.data(), 4, 1, 3);
  // ... equals two chunks of two steps of the same stream.
  ReturnScaler split(0.9, 10.0);
  std::vector<float> b = r;
  split.Scale(b.data(), d.data(), 2, 1, 3);
  split.Scale(b.data() + 2, d.data() + 2, 2, 1, 3);
  for (int i = 0; i < 4; ++i) EXPECT_FLOAT_EQ(a[i], b[i]) << i;
  // A second chunk from another stream starts its return at 0, so it sees
  // G = 3, 7 instead of 0.9 * 2.9 + 3, ...
  ReturnScaler other(0.9, 10.0);
  std::vector<float> c = r;
  other.Scale(c.data(), d.data(), 2, 1, 3);
  other.Scale(c.data() + 2, d.data() + 2, 2, 1, 4);
  EXPECT_NE(a[2], c[2]);
  EXPECT_EQ(other.streams(), 2u);
}

TEST(BestTrackerTest, MovingAverageOverTheWindow) {
  BestTracker best(3);
  best.Add(1.0);
  best.Add(2.0);
  EXPECT_FALSE(best.TakeImprovement());  // window not full yet
  best.Add(3.0);
  EXPECT_TRUE(best.TakeImprovement());  // (1 + 2 + 3) / 3
  EXPECT_DOUBLE_EQ(best.best(), 2.0);
  EXPECT_FALSE(best.TakeImprovement());  // the same window again
  best.Add(0.0);                         // (2 + 3 + 0) / 3 = 5/3
  EXPECT_FALSE(best.TakeImprovement());
  EXPECT_NEAR(best.mean(), 5.0 / 3.0, 1e-12);
  best.Add(10.0);  // (3 + 0 + 10) / 3 = 13/3
  EXPECT_TRUE(best.TakeImprovement());
  EXPECT_NEAR(best.best(), 13.0 / 3.0, 1e-12);
}

TEST(BestTrackerTest, RestoredBestIsTheBarAfterResume) {
  BestTracker best(2);
  best.RestoreBest(5.0);
  best.Add(4.0);
  best.Add(5.0);
  EXPECT_FALSE(best.TakeImprovement());  // 4.5 < 5
  best.Add(6.0);
  EXPECT_TRUE(best.TakeImprovement());  // 5.5
  EXPECT_DOUBLE_EQ(best.best(), 5.5);
}

TEST(BestTrackerTest, WindowZeroIsOff) {
  BestTracker best(0);
  for (int i = 0; i < 10; ++i) best.Add(i);
  EXPECT_FALSE(best.TakeImprovement());
}

}  // namespace
}  // namespace crowdrl::learner
