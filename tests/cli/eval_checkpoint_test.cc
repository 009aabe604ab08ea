// Tests for `crowdrl eval --checkpoint`: a learned policy evaluated by the
// binary, results independent of the thread count, bad checkpoints refused.
#include <fstream>

#include "absl/strings/str_cat.h"
#include "config/config.h"
#include "gtest/gtest.h"
#include "learner/checkpoint.h"
#include "learner/local_trainer.h"
#include "tests/test_util.h"

namespace crowdrl {
namespace {

using ::crowdrl::testing::Field;
using ::crowdrl::testing::RunCrowdrl;

std::string WriteCheckpoint(const std::string& dir) {
  auto config = LoadRunConfig("", {"env.human_num=5", "ppo.num_envs=2", "ppo.num_steps=4",
                                   "ppo.minibatches=1", "ppo.epochs=1"});
  EXPECT_TRUE(config.ok());
  auto trainer = learner::LocalTrainer::Create(*config);
  EXPECT_TRUE(trainer.ok());
  (*trainer)->Iterate();
  const std::string path = learner::CheckpointPath(dir, 1);
  EXPECT_TRUE(learner::SaveCheckpoint(path, *config, (*trainer)->counters(),
                                      (*trainer)->ppo().net(), nullptr, nullptr)
                  .ok());
  return path;
}

TEST(EvalCheckpointTest, ResultsDoNotDependOnThreadsAndRowsFollowDensities) {
  const std::string dir = testing::MakeTempDir("eval_ckpt");
  const std::string ckpt = WriteCheckpoint(dir);
  std::vector<std::string> rows[2];
  for (int threads : {1, 2}) {
    const std::string out = absl::StrCat(dir, "/eval", threads, ".json");
    const auto r = RunCrowdrl({"eval", "--checkpoint=" + ckpt, "--cases=12", "--humans=5,10",
                               absl::StrCat("--threads=", threads), "--out=" + out});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("checkpoint:"), std::string::npos) << r.out;
    const auto json = testing::ParseJsonOrDie(testing::ReadFileOrDie(out));
    const auto& results = Field(json, "results").list_value().values();
    ASSERT_EQ(results.size(), 2);
    EXPECT_EQ(Field(results[1], "humans").number_value(), 10);
    for (const auto& row : results) {
      std::string key;
      for (const char* f : {"success_rate", "collision_rate", "timeout_rate",
                            "intrusion_time_ratio", "mean_return"}) {
        absl::StrAppend(&key, f, "=", Field(row, f).number_value(), ";");
      }
      rows[threads - 1].push_back(key);
    }
  }
  EXPECT_EQ(rows[0], rows[1]);
}

TEST(EvalCheckpointTest, RefusesMismatchedLayoutAndBadFiles) {
  const std::string dir = testing::MakeTempDir("eval_ckpt_bad");
  const std::string ckpt = WriteCheckpoint(dir);
  EXPECT_EQ(RunCrowdrl({"eval", "--checkpoint=" + ckpt, "--cases=2", "--set",
                        "env.predictor=none"})
                .exit_code,
            2);
  EXPECT_EQ(RunCrowdrl({"eval", "--checkpoint=" + ckpt, "--robot_policy=orca"}).exit_code, 2);
  const std::string garbage = dir + "/garbage.pt";
  std::ofstream(garbage) << "garbage";
  const auto r = RunCrowdrl({"eval", "--checkpoint=" + garbage, "--cases=2"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find(garbage), std::string::npos) << r.err;
}

}  // namespace
}  // namespace crowdrl
