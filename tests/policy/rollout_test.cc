// policy/rollout.h, chunk_codec.h and weights.h: collection is a pure
// function of the seeds, chunks round-trip and pass validation, weights
// round-trip and refuse another architecture.
#include "policy/rollout.h"

#include <set>

#include "config/config.h"
#include "config/env_params.h"
#include "env/seeds.h"
#include "gtest/gtest.h"
#include "learner/chunk_validation.h"
#include "policy/chunk_codec.h"
#include "policy/policy.h"
#include "policy/weights.h"

namespace crowdrl::policy {
namespace {

v1::RunConfig Config(const std::vector<std::string>& overrides = {}) {
  auto config = LoadRunConfig("", overrides);
  EXPECT_TRUE(config.ok()) << config.status();
  return *config;
}

struct Collected {
  RolloutBatch batch;
  RolloutInfo info;
};

Collected CollectOnce(const v1::RunConfig& config, uint32_t stream, int envs, int steps,
                      ActorCritic net) {
  env::EnvBatch batch(envs, ToEnvParams(config.env()), ToRewardParams(config.reward()),
                      [&](int i, int64_t episode) {
                        return env::ActorSeed(config.seed(), stream, i, episode);
                      });
  batch.Reset();
  RolloutCollector collector(&batch, net->dims().gru_hidden,
                             SamplingSeed(config.seed(), stream));
  Collected out;
  collector.Collect(net, steps, &out.info);  // a second call continues the first
  out.batch = collector.Collect(net, steps, &out.info);
  return out;
}

TEST(RolloutTest, SameSeedsGiveIdenticalRolloutsOtherStreamsDiffer) {
  const v1::RunConfig config = Config({"env.human_num=4"});
  auto net = MakeNetwork(config);
  ASSERT_TRUE(net.ok());
  const Collected a = CollectOnce(config, 0, 3, 20, *net);
  const Collected b = CollectOnce(config, 0, 3, 20, *net);
  const Collected c = CollectOnce(config, 1, 3, 20, *net);
  EXPECT_TRUE(torch::equal(a.batch.obs, b.batch.obs));
  EXPECT_TRUE(torch::equal(a.batch.actions, b.batch.actions));
  EXPECT_TRUE(torch::equal(a.batch.hidden0, b.batch.hidden0));
  EXPECT_TRUE(torch::equal(a.batch.bootstrap_value, b.batch.bootstrap_value));
  EXPECT_FALSE(torch::equal(a.batch.obs, c.batch.obs));
  EXPECT_FALSE(torch::equal(a.batch.actions, c.batch.actions));
  // The second rollout starts from a carried-over, non-zero GRU state.
  EXPECT_GT(a.batch.hidden0.abs().sum().item<float>(), 0.0f);
  EXPECT_EQ(a.batch.obs.sizes(), (std::vector<int64_t>{20, 3, a.batch.obs.size(2)}));
}

TEST(RolloutTest, ChunkRoundTripsAndPassesValidation) {
  const v1::RunConfig config = Config({"env.human_num=4"});
  auto net = MakeNetwork(config);
  ASSERT_TRUE(net.ok());
  const Collected c = CollectOnce(config, 0, 2, 50, *net);
  const v1::TrajectoryChunk chunk = EncodeChunk(c.batch, c.info);
  const learner::ChunkSpec spec{50, 2, c.batch.obs.size(2), (*net)->dims().gru_hidden};
  const absl::Status valid = learner::ValidateChunkTensors(chunk, spec);
  EXPECT_TRUE(valid.ok()) << valid;
  const RolloutBatch back = DecodeChunk(chunk);
  EXPECT_TRUE(torch::equal(back.obs, c.batch.obs));
  EXPECT_TRUE(torch::equal(back.starts, c.batch.starts));
  EXPECT_TRUE(torch::equal(back.hidden0, c.batch.hidden0));
  EXPECT_TRUE(torch::equal(back.actions, c.batch.actions));
  EXPECT_TRUE(torch::equal(back.log_probs, c.batch.log_probs));
  EXPECT_TRUE(torch::equal(back.values, c.batch.values));
  EXPECT_TRUE(torch::equal(back.rewards, c.batch.rewards));
  EXPECT_TRUE(torch::equal(back.dones, c.batch.dones));
  EXPECT_TRUE(torch::equal(back.bootstrap_value, c.batch.bootstrap_value));
  EXPECT_TRUE(torch::equal(back.bootstrap_obs, c.batch.bootstrap_obs));
  EXPECT_EQ(chunk.episodes_size(), static_cast<int>(c.info.finished.size()));
  // The per-term sums add up to the rewards of the chunk's 2 rollouts.
  const v1::RewardTermSums& t = chunk.reward_terms();
  EXPECT_NEAR(t.goal() + t.collision() + t.timeout() + t.disc() + t.pred() + t.pot(),
              c.info.term_sums.total(), 1e-9);
}

TEST(ActorSeedTest, DistinctAndNeverATestSeed) {
  std::set<uint32_t> seen;
  for (uint32_t stream = 0; stream < 6; ++stream) {
    for (int env = 0; env < env::kMaxEnvsPerActor; env += 7) {
      for (int64_t episode = 0; episode < 200; ++episode) {
        const uint32_t s = env::ActorSeed(3, stream, env, episode);
        EXPECT_GE(s, env::kTrainSeedBase);
        EXPECT_TRUE(seen.insert(s).second) << stream << " " << env << " " << episode;
      }
    }
  }
}

TEST(WeightsTest, RoundTripAndArchitectureCheck) {
  const v1::RunConfig config = Config();
  auto a = MakeNetwork(config);
  auto b = MakeNetwork(Config({"seed=5"}));
  ASSERT_TRUE(a.ok() && b.ok());
  const std::string bytes = SerializeWeights(*a);
  ASSERT_TRUE(DeserializeWeights(bytes, *b).ok());
  for (const auto& p : (*a)->named_parameters()) {
    EXPECT_TRUE(torch::equal(p.value(), (*b)->named_parameters()[p.key()])) << p.key();
  }
  auto other = MakeNetwork(Config({"policy.kind=dsrnn"}));
  ASSERT_TRUE(other.ok());
  const absl::Status wrong = DeserializeWeights(bytes, *other);
  EXPECT_EQ(wrong.code(), absl::StatusCode::kInvalidArgument) << wrong;
  const absl::Status corrupt = DeserializeWeights(bytes.substr(0, bytes.size() / 2), *b);
  EXPECT_EQ(corrupt.code(), absl::StatusCode::kDataLoss) << corrupt;
  EXPECT_EQ(DeserializeWeights("not an archive", *b).code(), absl::StatusCode::kDataLoss);
}

}  // namespace
}  // namespace crowdrl::policy
