// Tests for learner/checkpoint.h: round trips, retention, bad files.
#include "learner/checkpoint.h"

#include <filesystem>
#include <fstream>

#include "config/config.h"
#include "gtest/gtest.h"
#include "learner/local_trainer.h"
#include "policy/policy.h"
#include "tests/test_util.h"

namespace crowdrl::learner {
namespace {

v1::RunConfig SmallConfig(const std::string& kind = "lite") {
  auto config = LoadRunConfig("", {"ppo.num_envs=2", "ppo.num_steps=4", "ppo.epochs=1",
                                   "ppo.minibatches=1", "env.human_num=4",
                                   "policy.kind=" + kind});
  EXPECT_TRUE(config.ok()) << config.status();
  return *config;
}

TEST(CheckpointTest, SaveThenLoadGivesBitIdenticalOutputsAndState) {
  const std::string dir = testing::MakeTempDir("ckpt_roundtrip");
  auto trainer = LocalTrainer::Create(SmallConfig());
  ASSERT_TRUE(trainer.ok());
  (*trainer)->Iterate();  // non-trivial weights and Adam state
  const RolloutBatch probe = (*trainer)->Collect();
  const std::string path = CheckpointPath(dir, 1);
  TrainingCounters counters{1, 8, 1};
  CROWDRL_ASSERT_OK(SaveCheckpoint(path, (*trainer)->config(), counters,
                                   (*trainer)->ppo().net(), &(*trainer)->ppo().optimizer(),
                                   &(*trainer)->ppo().generator()));
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));

  auto loaded = LoadCheckpoint(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->counters.updates, 1);
  EXPECT_EQ(loaded->counters.env_steps, 8);
  EXPECT_EQ(loaded->config.SerializeAsString(), (*trainer)->config().SerializeAsString());
  const int64_t t = probe.steps(), e = probe.envs();
  const torch::Tensor obs = probe.obs.reshape({t * e, -1});
  const torch::Tensor starts = probe.starts.reshape({t * e});
  auto a = (*trainer)->ppo().net()->Forward(obs, probe.hidden0, starts);
  auto b = loaded->net->Forward(obs, probe.hidden0, starts);
  EXPECT_TRUE(torch::equal(a.mean, b.mean));
  EXPECT_TRUE(torch::equal(a.value, b.value));

  // Resume into a fresh trainer: weights, optimizer and generator restored.
  auto fresh = LocalTrainer::Create(SmallConfig());
  ASSERT_TRUE(fresh.ok());
  policy::ActorCritic net = (*fresh)->ppo().net();
  auto resumed = LoadCheckpoint(path, &net, &(*fresh)->ppo().optimizer(),
                                &(*fresh)->ppo().generator());
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  EXPECT_TRUE(torch::equal(net->Forward(obs, probe.hidden0, starts).mean, a.mean));
  EXPECT_TRUE(torch::equal(torch::randn({4}, (*fresh)->ppo().generator()),
                           torch::randn({4}, (*trainer)->ppo().generator())));
}

TEST(CheckpointTest, RejectsCorruptTruncatedAndForeignFilesNamingThePath) {
  const std::string dir = testing::MakeTempDir("ckpt_bad");
  auto trainer = LocalTrainer::Create(SmallConfig());
  ASSERT_TRUE(trainer.ok());
  const std::string good = CheckpointPath(dir, 3);
  CROWDRL_ASSERT_OK(SaveCheckpoint(good, (*trainer)->config(), {}, (*trainer)->ppo().net(),
                                   nullptr, nullptr));
  const std::string truncated = dir + "/truncated.pt";
  {
    const std::string bytes = testing::ReadFileOrDie(good);
    std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  const std::string garbage = dir + "/garbage.pt";
  std::ofstream(garbage) << "not a checkpoint at all";
  for (const std::string& path : {truncated, garbage}) {
    const auto r = LoadCheckpoint(path);
    ASSERT_FALSE(r.ok()) << path;
    EXPECT_EQ(r.status().code(), absl::StatusCode::kDataLoss) << r.status();
    EXPECT_NE(r.status().message().find(path), std::string::npos) << r.status();
  }
  EXPECT_EQ(LoadCheckpoint(dir + "/missing.pt").status().code(), absl::StatusCode::kNotFound);

  // A checkpoint of another architecture does not load into this network.
  auto other = LocalTrainer::Create(SmallConfig("crowdnav"));
  ASSERT_TRUE(other.ok());
  policy::ActorCritic crowdnav = (*other)->ppo().net();
  const auto mismatch = LoadCheckpoint(good, &crowdnav);
  EXPECT_EQ(mismatch.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(mismatch.status().message().find(good), std::string::npos);
}

// Parameters of a and b, tensor by tensor, bit for bit.
bool SameWeights(policy::ActorCritic& a, policy::ActorCritic& b) {
  const std::vector<torch::Tensor> pa = a->parameters(), pb = b->parameters();
  if (pa.size() != pb.size()) return false;
  for (size_t i = 0; i < pa.size(); ++i) {
    if (!torch::equal(pa[i], pb[i])) return false;
  }
  return true;
}

TEST(CheckpointTest, InitialWeightsComeFromInitCheckpointWhateverTheCrowdSize) {
  const std::string dir = testing::MakeTempDir("ckpt_init");
  auto trainer = LocalTrainer::Create(SmallConfig());
  ASSERT_TRUE(trainer.ok());
  (*trainer)->Iterate();
  const std::string path = CheckpointPath(dir, 1);
  CROWDRL_ASSERT_OK(SaveCheckpoint(path, (*trainer)->config(), {1, 8, 1},
                                   (*trainer)->ppo().net(), nullptr, nullptr));
  auto with = [&](const std::vector<std::string>& sets) {
    std::vector<std::string> all = {"ppo.num_envs=2", "env.human_num=6", "seed=7"};
    all.insert(all.end(), sets.begin(), sets.end());
    auto config = LoadRunConfig("", all);
    EXPECT_TRUE(config.ok()) << config.status();
    return *config;
  };

  // Without the field: the seeded initialisation, untouched.
  const v1::RunConfig plain = with({});
  policy::ActorCritic fresh = *policy::MakeNetwork(plain);
  policy::ActorCritic reference = *policy::MakeNetwork(plain);
  auto none = LoadInitialWeights(plain, &fresh);
  ASSERT_TRUE(none.ok()) << none.status();
  EXPECT_EQ(none->updates, 0);
  EXPECT_TRUE(SameWeights(fresh, reference));
  EXPECT_FALSE(SameWeights(fresh, (*trainer)->ppo().net()));

  // With it: the source's weights (trained at 4 humans, used at 6).
  const v1::RunConfig init = with({"policy.init_checkpoint=" + path});
  auto counters = LoadInitialWeights(init, &fresh);
  ASSERT_TRUE(counters.ok()) << counters.status();
  EXPECT_EQ(counters->updates, 1);
  EXPECT_EQ(counters->env_steps, 8);
  EXPECT_TRUE(SameWeights(fresh, (*trainer)->ppo().net()));

  // Each refusal names the field and the path.
  const auto expect_error = [&](const std::vector<std::string>& sets, absl::StatusCode code,
                                const std::string& says) {
    const v1::RunConfig config = with(sets);
    policy::ActorCritic net = *policy::MakeNetwork(config);
    const absl::Status s = LoadInitialWeights(config, &net).status();
    EXPECT_EQ(s.code(), code) << s;
    EXPECT_NE(s.message().find("policy.init_checkpoint " + config.policy().init_checkpoint()),
              std::string::npos)
        << s;
    EXPECT_NE(s.message().find(says), std::string::npos) << s;
  };
  expect_error({"policy.init_checkpoint=" + dir}, absl::StatusCode::kInvalidArgument,
               "is a directory");
  expect_error({"policy.init_checkpoint=" + dir + "/missing.pt"}, absl::StatusCode::kNotFound,
               "does not exist");
  expect_error({"policy.init_checkpoint=" + path, "policy.kind=crowdnav"},
               absl::StatusCode::kInvalidArgument, "holds a `lite` network");
  // Another observation layout: the same kind, other input widths.
  expect_error({"policy.init_checkpoint=" + path, "env.predictor=none"},
               absl::StatusCode::kInvalidArgument, path);
}

TEST(CheckpointTest, PruneKeepsTheNewest) {
  const std::string dir = testing::MakeTempDir("ckpt_prune");
  auto trainer = LocalTrainer::Create(SmallConfig());
  ASSERT_TRUE(trainer.ok());
  for (int u : {5, 10, 100, 1000}) {
    CROWDRL_ASSERT_OK(SaveCheckpoint(CheckpointPath(dir, u), (*trainer)->config(), {u, 0, u},
                                     (*trainer)->ppo().net(), nullptr, nullptr));
  }
  CROWDRL_ASSERT_OK(PruneCheckpoints(dir, 2));
  const auto left = ListCheckpoints(dir);
  ASSERT_EQ(left.size(), 2u);
  EXPECT_EQ(left[0], CheckpointPath(dir, 100));
  EXPECT_EQ(left[1], CheckpointPath(dir, 1000));
}

}  // namespace
}  // namespace crowdrl::learner
