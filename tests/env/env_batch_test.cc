// Tests for env/env_batch.h: auto-reset, seeds, byte-identical determinism.
#include "env/env_batch.h"

#include <cstring>
#include <set>

#include "env/seeds.h"
#include "gtest/gtest.h"

namespace crowdrl::env {
namespace {

std::vector<double> Actions(int step, int k) {
  std::vector<double> a(2 * k);
  for (int i = 0; i < k; ++i) {
    a[2 * i] = std::cos(0.1 * step + i);
    a[2 * i + 1] = std::sin(0.07 * step - i);
  }
  return a;
}

TEST(EnvBatchTest, SameSeedsGiveByteIdenticalObservationsAndRewards) {
  EnvParams p;
  p.human_num = 10;
  EnvBatch a(4, p, RewardParams{}), b(4, p, RewardParams{});
  a.Reset();
  b.Reset();
  for (int step = 0; step < 300; ++step) {
    const std::vector<double> act = Actions(step, 4);
    a.Step(act.data());
    b.Step(act.data());
    ASSERT_EQ(std::memcmp(a.observations().data(), b.observations().data(),
                          a.observations().size() * sizeof(float)),
              0)
        << "step " << step;
    ASSERT_EQ(std::memcmp(a.rewards().data(), b.rewards().data(),
                          a.rewards().size() * sizeof(float)),
              0);
    ASSERT_EQ(a.dones(), b.dones());
  }
  const auto fa = a.TakeFinished(), fb = b.TakeFinished();
  ASSERT_EQ(fa.size(), fb.size());
  EXPECT_GT(fa.size(), 0u);
  for (size_t i = 0; i < fa.size(); ++i) EXPECT_EQ(fa[i].seed, fb[i].seed);
}

TEST(EnvBatchTest, AutoResetStartsTheNextSeedOfThatEnv) {
  EnvParams p;
  p.human_num = 5;
  const int k = 3;
  EnvBatch batch(k, p, RewardParams{});
  batch.Reset();
  std::set<uint32_t> seeds;
  for (int i = 0; i < k; ++i) seeds.insert(batch.env(i).seed());
  int resets = 0;
  for (int step = 0; step < 600; ++step) {
    const std::vector<double> act = Actions(step, k);
    batch.Step(act.data());
    for (int i = 0; i < k; ++i) {
      if (!batch.dones()[i]) continue;
      ++resets;
      const uint32_t seed = batch.env(i).seed();
      EXPECT_TRUE(seeds.insert(seed).second) << "seed repeated: " << seed;
      EXPECT_EQ((seed - kTrainSeedBase) % k, static_cast<uint32_t>(i));
      // The row holds the new episode's first observation.
      CrowdEnv fresh(p, RewardParams{});
      fresh.Reset(seed);
      EXPECT_EQ(std::memcmp(batch.observations().data() + i * batch.observation_size(),
                            fresh.observation().data(),
                            fresh.observation().size() * sizeof(float)),
                0);
    }
  }
  EXPECT_GT(resets, 0);
  for (uint32_t s : seeds) EXPECT_GE(s, kTrainSeedBase);  // never a test seed
}

TEST(SeedsTest, EvaluationProtocols) {
  const auto ours = EvaluationSeeds("crowdrl", 4);
  ASSERT_TRUE(ours.ok());
  EXPECT_EQ(*ours, (std::vector<uint32_t>{1425, 1426, 1427, 1428}));
  const auto crowdnav = EvaluationSeeds("crowdnav", 5);
  ASSERT_TRUE(crowdnav.ok());
  EXPECT_EQ(*crowdnav, (std::vector<uint32_t>{1425, 1425, 1427, 1427, 1429}));
  EXPECT_EQ(EvaluationSeeds("other", 4).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(EvaluationSeeds("crowdrl", 0).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(SeedsTest, ValidationCasesStartAtTheirOwnSeed) {
  const auto ours = EvaluationSeeds("crowdrl", 3, kValidationSeedBase);
  ASSERT_TRUE(ours.ok());
  EXPECT_EQ(*ours, (std::vector<uint32_t>{425, 426, 427}));
  const auto crowdnav = EvaluationSeeds("crowdnav", 4, kValidationSeedBase);
  ASSERT_TRUE(crowdnav.ok());
  EXPECT_EQ(*crowdnav, (std::vector<uint32_t>{425, 425, 427, 427}));
  // 1000 validation cases end just below the first test case.
  const auto all = EvaluationSeeds("crowdrl", kMaxTestCases, kValidationSeedBase);
  ASSERT_TRUE(all.ok());
  EXPECT_LT(all->back(), kTestSeedBase);
}

}  // namespace
}  // namespace crowdrl::env
