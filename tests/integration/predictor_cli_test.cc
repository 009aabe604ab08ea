// The GST predictor end to end through the crowdrl binary: collect, train,
// eval (table and JSON), its refusals of bad input, and a policy trained
// with env.predictor gst through the real learner and two actors, then
// evaluated from its run directory and, after the model moved, from an
// exported copy (crowdrl export).
#include <filesystem>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "gtest/gtest.h"
#include "tests/test_util.h"

namespace crowdrl {
namespace {

using ::crowdrl::testing::CommandResult;
using ::crowdrl::testing::Field;
using ::crowdrl::testing::RunCrowdrl;

// A small model, trained for a few steps on 6-human crowds.
std::string TrainSmallModel(const std::string& dir) {
  const CommandResult collect = RunCrowdrl(
      {"predictor", "collect", "--humans=6", "--episodes=20", "--out=" + dir + "/t.traj"});
  EXPECT_EQ(collect.exit_code, 0) << collect.err;
  EXPECT_NE(collect.out.find("20 episodes"), std::string::npos) << collect.out;
  const CommandResult train = RunCrowdrl({"predictor", "train", "--input=" + dir + "/t.traj",
                                          "--out=" + dir + "/p", "--steps=40"});
  EXPECT_EQ(train.exit_code, 0) << train.err;
  EXPECT_NE(train.err.find("crowdrl predictor train: step 40/40 (100%)"), std::string::npos)
      << train.err;
  return dir + "/p/gst.pt";
}

TEST(PredictorCliTest, CollectTrainEvalAndTheirRefusals) {
  const std::string dir = testing::MakeTempDir("predictor_cli");
  const std::string model = TrainSmallModel(dir);
  ASSERT_TRUE(std::filesystem::exists(model));
  const CommandResult eval = RunCrowdrl({"predictor", "eval", "--model=" + model, "--humans=6",
                                         "--episodes=5", "--out=" + dir + "/e.json"});
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  for (const char* row : {"| gst |", "| const_vel |", "| truth |"}) {
    EXPECT_NE(eval.out.find(row), std::string::npos) << eval.out;
  }
  const auto json = testing::ParseJsonOrDie(testing::ReadFileOrDie(dir + "/e.json"));
  const auto& rows = Field(json, "predictors").list_value().values();
  ASSERT_EQ(rows.size(), 3);
  for (const auto& row : rows) {
    EXPECT_GT(Field(row, "samples").number_value(), 0);
    EXPECT_GE(Field(row, "fde").number_value(), 0.0);
  }
  // The truth roll-out is all but exact; nothing else is.
  EXPECT_LT(Field(rows[2], "ade").number_value(), Field(rows[1], "ade").number_value());

  // Bad input ends with a message and exit code 2, never a crash.
  const CommandResult foreign = RunCrowdrl({"predictor", "eval", "--model=" + dir + "/t.traj"});
  EXPECT_EQ(foreign.exit_code, 2);
  EXPECT_NE(foreign.err.find("not a crowdrl trajectory-predictor model"), std::string::npos)
      << foreign.err;
  const CommandResult missing = RunCrowdrl({"predictor", "eval", "--model=" + dir + "/none.pt"});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("no predictor model file"), std::string::npos) << missing.err;
  const CommandResult no_model = RunCrowdrl({"config", "--set", "env.predictor=gst"});
  EXPECT_EQ(no_model.exit_code, 2);
  EXPECT_NE(no_model.err.find("env.predictor_model: empty"), std::string::npos) << no_model.err;
  const CommandResult horizon =
      RunCrowdrl({"config", "--set", "env.predictor=gst", "--set", "env.predictor_model=" + model,
                  "--set", "env.predict_steps=3"});
  EXPECT_EQ(horizon.exit_code, 2);
  EXPECT_NE(horizon.err.find("predicts 5 steps, env.predict_steps is 3"), std::string::npos)
      << horizon.err;
  const CommandResult policy_file = RunCrowdrl(
      {"config", "--set", "env.predictor=gst", "--set", "env.predictor_model=" + dir + "/t.traj"});
  EXPECT_EQ(policy_file.exit_code, 2) << policy_file.err;
  const CommandResult no_data = RunCrowdrl(
      {"predictor", "train", "--input=" + dir + "/none.traj", "--out=" + dir + "/q"});
  EXPECT_EQ(no_data.exit_code, 2);
  EXPECT_NE(no_data.err.find("no trajectory file"), std::string::npos) << no_data.err;
  // A finished run is not overwritten; --resume continues it (here: done).
  EXPECT_NE(RunCrowdrl({"predictor", "train", "--input=" + dir + "/t.traj",
                        "--out=" + dir + "/p", "--steps=40"})
                .exit_code,
            0);
  EXPECT_EQ(RunCrowdrl({"predictor", "train", "--input=" + dir + "/t.traj", "--out=" + dir + "/p",
                        "--steps=40", "--resume"})
                .exit_code,
            0);
}

TEST(PredictorCliTest, APolicyTrainsWithGstThroughTheLearnerAndActors) {
  const std::string dir = testing::MakeTempDir("predictor_train");
  const std::string model = TrainSmallModel(dir);
  const std::string run = dir + "/run";
  // 16 envs x 30 steps = 480 env steps per update: 3 updates.
  const CommandResult train = RunCrowdrl(
      {"train", "--actors=2", "--skip_eval", "--run_dir=" + run, "--set", "env.human_num=6",
       "--set", "env.predictor=gst", "--set", "env.predictor_model=" + model, "--set",
       "ppo.epochs=1", "--set", "ppo.total_env_steps=1440", "--set",
       "checkpoint.validate_every_updates=0"},
      300);
  ASSERT_EQ(train.exit_code, 0) << train.err;
  const std::string curves = testing::ReadFileOrDie(run + "/curves.csv");
  const std::vector<std::string> lines = absl::StrSplit(curves, '\n', absl::SkipEmpty());
  EXPECT_EQ(lines.size(), 4u) << curves;  // header + 3 updates
  EXPECT_NE(testing::ReadFileOrDie(run + "/config.textproto").find("predictor_model"),
            std::string::npos);
  // The run's own config (gst, the model) drives its evaluation.
  const CommandResult eval =
      RunCrowdrl({"eval", "--checkpoint=" + run, "--cases=4", "--out=" + dir + "/eval.json"});
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  EXPECT_NE(eval.out.find("| humans |"), std::string::npos) << eval.out;

  // Shipping: the predictor moves, the run's path goes stale; export writes
  // a copy that names the new place and evaluates to the same numbers.
  const std::string moved = dir + "/shipped_gst.pt";
  std::filesystem::rename(model, moved);
  const CommandResult stale = RunCrowdrl({"eval", "--checkpoint=" + run, "--cases=4"});
  EXPECT_EQ(stale.exit_code, 2);
  EXPECT_NE(stale.err.find("env.predictor_model"), std::string::npos) << stale.err;
  const std::string copy = dir + "/exported.pt";
  const CommandResult exported = RunCrowdrl({"export", "--checkpoint=" + run, "--out=" + copy,
                                             "--set", "env.predictor_model=" + moved});
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  const CommandResult again =
      RunCrowdrl({"eval", "--checkpoint=" + copy, "--cases=4", "--out=" + dir + "/again.json"});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  // The table after its first line (which names the checkpoint file).
  const auto table = [](const std::string& out) { return out.substr(out.find('\n')); };
  EXPECT_EQ(table(again.out), table(eval.out));
  // Refused: a config whose network the weights do not fit, a model that is
  // not there, writing over the source, no --out.
  const CommandResult other_net =
      RunCrowdrl({"export", "--checkpoint=" + copy, "--out=" + dir + "/x.pt", "--set",
                  "policy.kind=crowdnav"});
  EXPECT_EQ(other_net.exit_code, 2);
  EXPECT_NE(other_net.err.find("architecture"), std::string::npos) << other_net.err;
  const CommandResult no_model = RunCrowdrl({"export", "--checkpoint=" + run,
                                             "--out=" + dir + "/x.pt"});
  EXPECT_EQ(no_model.exit_code, 2);
  EXPECT_NE(no_model.err.find("env.predictor_model"), std::string::npos) << no_model.err;
  EXPECT_EQ(RunCrowdrl({"export", "--checkpoint=" + copy, "--out=" + copy}).exit_code, 2);
  EXPECT_EQ(RunCrowdrl({"export", "--checkpoint=" + copy}).exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(dir + "/x.pt"));
}

}  // namespace
}  // namespace crowdrl
