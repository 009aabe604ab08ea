// Best-checkpoint selection, the lr schedule and return scaling through real
// `crowdrl train` / `crowdrl eval` processes on loopback.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "tests/integration/run_files.h"
#include "tests/test_util.h"

namespace crowdrl::testing {
namespace {

// 5 humans, 2 epochs, one actor with all 16 envs: 480 env steps per update.
std::vector<std::string> TrainArgs(const std::string& dir, int64_t budget) {
  return {"train",       "--actors=1",
          "--skip_eval", "--run_dir=" + dir,
          "--set",       "env.human_num=5",
          "--set",       "ppo.epochs=2",
          "--set",       absl::StrCat("ppo.total_env_steps=", budget),
          "--set",       "checkpoint.best_window=5",
          "--set",       "checkpoint.validate_every_updates=0",
          "--set",       "checkpoint.every_updates=4",
          "--set",       "ppo.lr=0.001",
          "--set",       "ppo.linear_lr_decay=true",
          "--set",       "ppo.return_scaling=true"};
}

TEST(TrainingOptionsTest, BestCheckpointKeptAcrossResumeAndEvalTakesIt) {
  const std::string dir = MakeTempDir("best_checkpoint");
  // A best.pt from a run that died before its first checkpoint is not kept.
  std::filesystem::create_directories(dir + "/checkpoints");
  std::ofstream(dir + "/checkpoints/best.pt") << "stale";

  const CommandResult first = RunCrowdrl(TrainArgs(dir, 4800), 240);
  ASSERT_EQ(first.exit_code, 0) << first.err;
  ASSERT_TRUE(std::filesystem::exists(dir + "/checkpoints/best.json"));
  const auto best1 = ReadJson(dir + "/checkpoints/best.json");
  const double update1 = Num(best1, "update");
  const double mean1 = Num(best1, "mean_return");
  EXPECT_GE(update1, 1);
  EXPECT_LE(update1, 10);
  EXPECT_EQ(Num(best1, "window"), 5);
  EXPECT_EQ(Num(best1, "env_steps"), 480 * update1);
  EXPECT_EQ(Num(ReadJson(dir + "/summary.json"), "best_checkpoint_update"),
            update1);
  const std::string best_bytes = ReadFileOrDie(dir + "/checkpoints/best.pt");
  EXPECT_NE(best_bytes, "stale");

  // Linear decay: update k starts after 480 (k - 1) env steps of 4800.
  const auto curves = ReadCurves(dir);
  ASSERT_EQ(curves.size(), 10u);
  for (size_t k = 1; k <= curves.size(); ++k) {
    EXPECT_NEAR(curves[k - 1].at("lr"),
                0.001 * (1.0 - 480.0 * (k - 1) / 4800.0), 1e-12)
        << k;
  }

  // Resume to twice the budget: the best so far is the bar to beat.
  std::vector<std::string> resume = TrainArgs(dir, 9600);
  resume.push_back("--resume");
  const CommandResult second = RunCrowdrl(resume, 240);
  ASSERT_EQ(second.exit_code, 0) << second.err;
  EXPECT_TRUE(absl::StrContains(second.err,
                                absl::StrCat("best checkpoint so far: update ",
                                             static_cast<int>(update1))))
      << second.err;
  const auto best2 = ReadJson(dir + "/checkpoints/best.json");
  EXPECT_GE(Num(best2, "mean_return"), mean1);
  if (Num(best2, "update") == update1) {
    EXPECT_EQ(ReadFileOrDie(dir + "/checkpoints/best.pt"), best_bytes);
  } else {
    EXPECT_GT(Num(best2, "update"), 10);
    EXPECT_GT(Num(best2, "mean_return"), mean1);
  }

  // eval --checkpoint=RUN_DIR takes the best and says so.
  const std::string out = dir + "/eval.json";
  const CommandResult eval =
      RunCrowdrl({"eval", "--checkpoint=" + dir, "--cases=4", "--humans=5",
                  "--out=" + out},
                 120);
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  EXPECT_TRUE(absl::StrContains(
      eval.err, "best.pt (best moving-average training return)"))
      << eval.err;
  EXPECT_EQ(Field(ReadJson(out), "checkpoint_kind").string_value(), "best");
  // On the validation cases, by flag.
  const CommandResult validation =
      RunCrowdrl({"eval", "--checkpoint=" + dir + "/checkpoints/best.pt",
                  "--cases=2", "--humans=5", "--first_seed=425"},
                 120);
  ASSERT_EQ(validation.exit_code, 0) << validation.err;
  EXPECT_TRUE(absl::StrContains(validation.out, "first_seed=425"))
      << validation.out;
  EXPECT_TRUE(absl::StrContains(validation.err, "(as given)"))
      << validation.err;
}

// checkpoint.validate_every_updates: best.pt is the weights that scored the
// highest validation success rate, validation.csv holds every validation, and
// both survive a resume.
TEST(TrainingOptionsTest, ValidationChoosesBestAndSurvivesResume) {
  const std::string dir = MakeTempDir("validation_best");
  auto args = [&dir](int64_t budget) {
    std::vector<std::string> a = TrainArgs(dir, budget);
    for (const char* s : {"checkpoint.validate_every_updates=4", "checkpoint.validation_cases=6"}) {
      a.push_back("--set");
      a.push_back(s);
    }
    return a;
  };
  const CommandResult first = RunCrowdrl(args(4800), 240);
  ASSERT_EQ(first.exit_code, 0) << first.err;
  // Updates 4 and 8, and the final weights at 10.
  auto rows = ReadCsv(dir + "/validation.csv");
  ASSERT_EQ(rows.size(), 3u);
  const double expected_updates[] = {4, 8, 10};
  int best_row = 0;
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(rows[i].at("update"), expected_updates[i]);
    EXPECT_EQ(rows[i].at("env_steps"), 480 * expected_updates[i]);
    EXPECT_EQ(rows[i].at("cases"), 6);
    EXPECT_NEAR(rows[i].at("success_rate") + rows[i].at("collision_rate") +
                    rows[i].at("timeout_rate"),
                1.0, 1e-8);
    // The first of equal scores stays best: only a strictly better one replaces it.
    const auto& b = rows[best_row];
    if (rows[i].at("success_rate") > b.at("success_rate") ||
        (rows[i].at("success_rate") == b.at("success_rate") &&
         rows[i].at("mean_return") > b.at("mean_return"))) {
      best_row = i;
    }
  }
  auto best = ReadJson(dir + "/checkpoints/best.json");
  EXPECT_EQ(Field(best, "selected_by").string_value(), "validation");
  EXPECT_EQ(Num(best, "update"), rows[best_row].at("update"));
  EXPECT_NEAR(Num(best, "validation_success_rate"), rows[best_row].at("success_rate"), 1e-8);
  EXPECT_EQ(Num(best, "validation_cases"), 6);
  EXPECT_EQ(Num(best, "validation_first_seed"), 425);
  EXPECT_EQ(Num(ReadJson(dir + "/summary.json"), "best_checkpoint_update"),
            rows[best_row].at("update"));

  // The validation run matches an eval of the same weights on the same cases.
  const std::string ckpt = dir + "/checkpoints/ckpt-000000010.pt";
  ASSERT_TRUE(std::filesystem::exists(ckpt));
  const CommandResult eval = RunCrowdrl({"eval", "--checkpoint=" + ckpt, "--cases=6",
                                         "--first_seed=425", "--out=" + dir + "/val10.json"},
                                        120);
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  const auto results = Field(ReadJson(dir + "/val10.json"), "results").list_value();
  ASSERT_EQ(results.values_size(), 1);
  EXPECT_NEAR(Num(results.values(0), "success_rate"), rows[2].at("success_rate"), 1e-8);
  EXPECT_NEAR(Num(results.values(0), "mean_return"), rows[2].at("mean_return"), 1e-6);
  // best.pt holds the weights that were validated (validation runs beside
  // training, on a copy of them), not those of a later update.
  const CommandResult best_eval =
      RunCrowdrl({"eval", "--checkpoint=" + dir + "/checkpoints/best.pt", "--cases=6",
                  "--first_seed=425", "--out=" + dir + "/best6.json"},
                 120);
  ASSERT_EQ(best_eval.exit_code, 0) << best_eval.err;
  const auto best_results = Field(ReadJson(dir + "/best6.json"), "results").list_value();
  ASSERT_EQ(best_results.values_size(), 1);
  EXPECT_NEAR(Num(best_results.values(0), "mean_return"), rows[best_row].at("mean_return"),
              1e-6);

  // A resume keeps the rows up to its checkpoint and the bar to beat.
  std::vector<std::string> resume = args(9600);
  resume.push_back("--resume");
  const CommandResult second = RunCrowdrl(resume, 240);
  ASSERT_EQ(second.exit_code, 0) << second.err;
  EXPECT_TRUE(absl::StrContains(second.err, "best checkpoint so far: update ")) << second.err;
  rows = ReadCsv(dir + "/validation.csv");
  ASSERT_EQ(rows.size(), 6u);  // 4, 8, 10, then 12, 16, 20
  EXPECT_EQ(rows[3].at("update"), 12);
  EXPECT_EQ(rows[5].at("update"), 20);
  best = ReadJson(dir + "/checkpoints/best.json");
  double top = -1;
  for (const auto& r : rows) top = std::max(top, r.at("success_rate"));
  EXPECT_NEAR(Num(best, "validation_success_rate"), top, 1e-8);

  const CommandResult picked =
      RunCrowdrl({"eval", "--checkpoint=" + dir, "--cases=2", "--humans=5"}, 120);
  ASSERT_EQ(picked.exit_code, 0) << picked.err;
  EXPECT_TRUE(absl::StrContains(picked.err, "best.pt (best validation success rate)"))
      << picked.err;
}

// The first row of an eval.json's results.
const google::protobuf::Value& FirstResult(const google::protobuf::Value& eval) {
  return Field(eval, "results").list_value().values(0);
}

TEST(TrainingOptionsTest, InitCheckpointStartsANewRunFromAnotherRunsWeights) {
  const std::string source = MakeTempDir("init_source");
  const CommandResult trained = RunCrowdrl(TrainArgs(source, 960), 240);
  ASSERT_EQ(trained.exit_code, 0) << trained.err;
  const std::string source_eval = source + "/eval_20.json";
  const CommandResult evaluated = RunCrowdrl(
      {"eval", "--checkpoint=" + source, "--cases=20", "--out=" + source_eval}, 120);
  ASSERT_EQ(evaluated.exit_code, 0) << evaluated.err;

  // A new run from the source directory: its best.pt, named in the log and
  // recorded in the run's config; fresh counters; the "initial" policy
  // evaluated before training is the source's, case for case.
  const std::string dir = MakeTempDir("init_target");
  std::vector<std::string> args = TrainArgs(dir, 480);
  args.erase(std::find(args.begin(), args.end(), "--skip_eval"));
  for (const std::string& a :
       {std::string("--eval_untrained"), std::string("--cases=20"), std::string("--set"),
        "policy.init_checkpoint=" + source}) {
    args.push_back(a);
  }
  const std::string best = source + "/checkpoints/best.pt";
  const CommandResult run = RunCrowdrl(args, 240);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(absl::StrContains(run.err, absl::StrCat("policy.init_checkpoint ", source, ": ",
                                                      best, " (best moving-average")))
      << run.err;
  EXPECT_TRUE(absl::StrContains(run.err, "new run starting from the weights of " + best))
      << run.err;
  EXPECT_TRUE(absl::StrContains(ReadFileOrDie(dir + "/config.textproto"),
                                absl::StrCat("init_checkpoint: \"", best, "\"")));
  EXPECT_TRUE(absl::StrContains(run.out, "initial -> ")) << run.out;
  const auto curves = ReadCurves(dir);
  ASSERT_EQ(curves.size(), 1u);
  EXPECT_EQ(curves[0].at("env_steps"), 480);
  const google::protobuf::Value before = FirstResult(ReadJson(dir + "/eval_untrained.json"));
  const google::protobuf::Value reference = FirstResult(ReadJson(source_eval));
  for (const char* key : {"success_rate", "collision_rate", "timeout_rate", "mean_return"}) {
    EXPECT_EQ(Num(before, key), Num(reference, key)) << key;
  }

  // --resume continues from the run's own checkpoint: the source may be gone,
  // and the same --set again leaves the recorded file as it was.
  std::filesystem::remove_all(source);
  std::vector<std::string> resume = TrainArgs(dir, 960);
  for (const std::string& a :
       {std::string("--resume"), std::string("--set"), "policy.init_checkpoint=" + source}) {
    resume.push_back(a);
  }
  const CommandResult resumed = RunCrowdrl(resume, 240);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_FALSE(absl::StrContains(resumed.err, "new run starting from")) << resumed.err;
  EXPECT_EQ(ReadCurves(dir).size(), 2u);
  EXPECT_TRUE(absl::StrContains(ReadFileOrDie(dir + "/config.textproto"),
                                absl::StrCat("init_checkpoint: \"", best, "\"")));

  // A path that is not there stops the run before it starts, naming the field.
  std::vector<std::string> missing = TrainArgs(MakeTempDir("init_missing"), 480);
  missing.push_back("--set");
  missing.push_back("policy.init_checkpoint=" + source);
  const CommandResult refused = RunCrowdrl(missing, 60);
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_TRUE(absl::StrContains(refused.err, "policy.init_checkpoint: checkpoint " + source +
                                                 " does not exist"))
      << refused.err;
}

// The models in models/ load and evaluate with this binary, from the source
// tree as a fresh clone has it (weights only, their own config; the GST rows
// name models/predictor/gst.pt relative to the repository, where this test
// runs them, as the README does).
TEST(TrainingOptionsTest, ShippedModelsEvaluateFromTheSourceTree) {
  std::filesystem::current_path(SourcePath("."));  // this test's own process (ctest)
  for (const std::string row : {"constvel_hhattn_crowdnav", "constvel_hhattn_ours",
                                "gst_hhattn_crowdnav", "gst_hhattn_ours"}) {
    const std::string model = SourcePath("models/" + row);
    const std::string out = MakeTempDir("shipped_" + row) + "/eval.json";
    const CommandResult r =
        RunCrowdrl({"eval", "--checkpoint=" + model, "--cases=8", "--out=" + out}, 120);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(absl::StrContains(r.err, model + "/checkpoints/best.pt (best validation"))
        << r.err;
    const google::protobuf::Value result = FirstResult(ReadJson(out));
    EXPECT_EQ(Num(result, "humans"), 20) << row;
    EXPECT_EQ(Num(result, "episodes"), 8) << row;
  }
}

TEST(TrainingOptionsTest, EvalOfADirectoryWithoutCheckpointsSaysSo) {
  const std::string dir = MakeTempDir("no_checkpoints");
  const CommandResult r =
      RunCrowdrl({"eval", "--checkpoint=" + dir, "--cases=1"}, 60);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(absl::StrContains(
      r.err, "without checkpoints/best.pt or checkpoints/ckpt-*.pt"))
      << r.err;
}

}  // namespace
}  // namespace crowdrl::testing
