// Tests for the crowdrl binary: each subcommand run as a real process.
#include <cmath>
#include <filesystem>
#include <regex>
#include <sstream>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "gtest/gtest.h"
#include "tests/test_util.h"

namespace crowdrl {
namespace {

using ::crowdrl::testing::CommandResult;
using ::crowdrl::testing::Field;
using ::crowdrl::testing::RunCrowdrl;

TEST(CrowdrlCliTest, SimScenarioReproducesCrowdNavInitialStates) {
  const auto root = testing::ParseJsonOrDie(testing::ReadFileOrDie(
      testing::SharedTestdata("crowdnav_initial_states.json")));
  for (const auto& sc : Field(root, "scenarios").list_value().values()) {
    const int seed = static_cast<int>(Field(sc, "seed").number_value());
    const int humans = static_cast<int>(Field(sc, "humans").number_value());
    SCOPED_TRACE(seed);
    const CommandResult r = RunCrowdrl(
        {"sim", "scenario", absl::StrCat("--seed=", seed),
         absl::StrCat("--humans=", humans), "--set",
         absl::StrCat("env.randomize_attributes=",
                      Field(sc, "randomize_attributes").bool_value() ? "true" : "false")});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto got = testing::ParseJsonOrDie(r.out);
    for (const char* key : {"px", "py", "gx", "gy", "radius", "v_pref"}) {
      EXPECT_NEAR(Field(Field(got, "robot"), key).number_value(),
                  Field(Field(sc, "robot"), key).number_value(), 1e-9);
    }
    const auto& want = Field(sc, "human_list").list_value().values();
    const auto& have = Field(got, "humans").list_value().values();
    ASSERT_EQ(have.size(), want.size());
    for (int i = 0; i < want.size(); ++i) {
      for (const char* key : {"px", "py", "gx", "gy", "radius", "v_pref"}) {
        EXPECT_NEAR(Field(have[i], key).number_value(),
                    Field(want[i], key).number_value(), 1e-9)
            << "human " << i << " " << key;
      }
      EXPECT_EQ(Field(have[i], "vx").number_value(), 0.0);
    }
  }
}

TEST(CrowdrlCliTest, SimOrcaAgreesWithReferenceVelocities) {
  const CommandResult r = RunCrowdrl(
      {"sim", "orca", "--input=" + testing::SharedTestdata("orca_cases_small.csv")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<std::string> got = absl::StrSplit(r.out, '\n', absl::SkipEmpty());
  std::vector<std::string> want = absl::StrSplit(
      testing::ReadFileOrDie(testing::SharedTestdata("orca_expected_small.csv")), '\n',
      absl::SkipEmpty());
  ASSERT_EQ(got.size(), want.size());
  EXPECT_EQ(got[0], "case,vx,vy");
  int close = 0;
  for (size_t i = 1; i < got.size(); ++i) {
    const std::vector<std::string> g = absl::StrSplit(got[i], ',');
    const std::vector<std::string> w = absl::StrSplit(want[i], ',');
    ASSERT_EQ(g.size(), 3u);
    EXPECT_EQ(g[0], w[0]);
    const double err = std::max(std::fabs(std::stod(g[1]) - std::stod(w[1])),
                                std::fabs(std::stod(g[2]) - std::stod(w[2])));
    EXPECT_LE(err, 1e-2) << got[i] << " vs " << want[i];
    close += err <= 1e-4;
  }
  EXPECT_GE(close, 0.99 * (got.size() - 1));
}

TEST(CrowdrlCliTest, SimRolloutWritesOneJsonObjectPerStep) {
  const std::string out = testing::MakeTempDir("rollout") + "/r.jsonl";
  const CommandResult r = RunCrowdrl({"sim", "rollout", "--seed=1425", "--humans=10",
                                      "--robot_policy=goal", "--out=" + out,
                                      "--set", "reward.kind=adaptive"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::string> lines =
      absl::StrSplit(testing::ReadFileOrDie(out), '\n', absl::SkipEmpty());
  ASSERT_GT(lines.size(), 1u);
  for (size_t i = 0; i < lines.size(); ++i) {
    const auto step = testing::ParseJsonOrDie(lines[i]);
    EXPECT_EQ(Field(step, "step").number_value(), static_cast<double>(i));
    EXPECT_DOUBLE_EQ(Field(step, "time").number_value(), 0.25 * i);
    EXPECT_EQ(Field(step, "humans").list_value().values_size(), 10);
    const auto& terms = Field(step, "terms");
    const double sum = Field(terms, "goal").number_value() +
                       Field(terms, "collision").number_value() +
                       Field(terms, "timeout").number_value() +
                       Field(terms, "disc").number_value() +
                       Field(terms, "pred").number_value() +
                       Field(terms, "pot").number_value();
    EXPECT_NEAR(sum, Field(step, "reward").number_value(), 1e-9);
    EXPECT_TRUE(Field(step, "risk").has_number_value());
    EXPECT_EQ(Field(step, "done").bool_value(), i + 1 == lines.size());
  }
  const auto last = testing::ParseJsonOrDie(lines.back());
  EXPECT_NE(Field(last, "outcome").string_value(), "nothing");
}

TEST(CrowdrlCliTest, EvalPrintsTableAndWritesJson) {
  const std::string out = testing::MakeTempDir("eval") + "/eval.json";
  const CommandResult r =
      RunCrowdrl({"eval", "--robot_policy=orca", "--cases=20", "--humans=10,20",
                  "--threads=2", "--out=" + out});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("| humans |"), std::string::npos) << r.out;
  const auto json = testing::ParseJsonOrDie(testing::ReadFileOrDie(out));
  const auto& results = Field(json, "results").list_value().values();
  ASSERT_EQ(results.size(), 2);
  for (const auto& row : results) {
    const double sr = Field(row, "success_rate").number_value();
    const double cr = Field(row, "collision_rate").number_value();
    const double tr = Field(row, "timeout_rate").number_value();
    EXPECT_NEAR(sr + cr + tr, 1.0, 1e-12);
    EXPECT_GE(Field(row, "intrusion_time_ratio").number_value(), 0.0);
    EXPECT_LE(Field(row, "intrusion_time_ratio").number_value(), 1.0);
    EXPECT_EQ(Field(row, "episodes").number_value(), 20);
  }
  EXPECT_EQ(Field(results[0], "humans").number_value(), 10);
}

TEST(CrowdrlCliTest, BadInputEndsWithMessageAndExitCodeTwo) {
  const CommandResult bad_set = RunCrowdrl({"config", "--set", "reward.adaptive.sigma=-1"});
  EXPECT_EQ(bad_set.exit_code, 2);
  EXPECT_NE(bad_set.err.find("reward.adaptive.sigma must be in (0, 1000], got -1"),
            std::string::npos)
      << bad_set.err;
  EXPECT_EQ(RunCrowdrl({"eval", "--robot_policy=teleport"}).exit_code, 2);
  EXPECT_EQ(RunCrowdrl({"sim", "scenario", "--humans=abc"}).exit_code, 2);
  EXPECT_EQ(RunCrowdrl({"sim", "orca", "--input=/nonexistent.csv"}).exit_code, 2);
  EXPECT_EQ(RunCrowdrl({"sim", "teleport"}).exit_code, 2);
  EXPECT_EQ(RunCrowdrl({"bench", "env", "--seconds=-1"}).exit_code, 2);
  EXPECT_NE(RunCrowdrl({"eval", "--no_such_flag=1"}).exit_code, 0);
}

// bench env --checkpoint: a shipped policy through the actor's rollout loop
// (a smoke test of the command; no timing is checked), and a --predictor
// whose observation layout the network cannot read is refused.
TEST(CrowdrlCliTest, BenchEnvRunsAPolicyThroughTheRolloutLoop) {
  const std::string model = testing::SourcePath("models/constvel_hhattn_crowdnav");
  const CommandResult r = RunCrowdrl({"bench", "env", "--checkpoint=" + model, "--humans=5",
                                      "--envs=2", "--seconds=0.2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("| in network |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\n| 5 | "), std::string::npos) << r.out;
  const CommandResult other = RunCrowdrl(
      {"bench", "env", "--checkpoint=" + model, "--predictor=none", "--seconds=0.2"});
  EXPECT_EQ(other.exit_code, 2);
  EXPECT_NE(other.err.find("numbers per human slot"), std::string::npos) << other.err;
}

// A flag of another command is refused, not ignored (issue 17 item 7).
TEST(CrowdrlCliTest, AFlagOfAnotherCommandIsRefused) {
  const CommandResult actor = RunCrowdrl({"actor", "--run_dir=/tmp/x", "--learner=127.0.0.1:1"});
  EXPECT_EQ(actor.exit_code, 2);
  EXPECT_NE(actor.err.find("crowdrl actor: --run_dir is not a flag of this command; "
                           "`crowdrl actor --help` lists its flags"),
            std::string::npos)
      << actor.err;
  const CommandResult sim = RunCrowdrl({"sim", "scenario", "--checkpoint=x"});
  EXPECT_EQ(sim.exit_code, 2);
  EXPECT_NE(sim.err.find("--checkpoint is not a flag of this command"), std::string::npos)
      << sim.err;
  // Its own flags still work, --out among them.
  EXPECT_EQ(RunCrowdrl({"sim", "scenario", "--seed=3", "--out=/dev/null"}).exit_code, 0);
  EXPECT_EQ(RunCrowdrl({"config", "--out=/dev/null"}).exit_code, 0);
}

TEST(CrowdrlCliTest, HelpListsEachCommandsFlags) {
  const CommandResult top = RunCrowdrl({"--help"});
  EXPECT_EQ(top.exit_code, 0);
  EXPECT_NE(top.out.find("sim rollout"), std::string::npos);
  const CommandResult eval_help = RunCrowdrl({"eval", "--help"});
  EXPECT_EQ(eval_help.exit_code, 0);
  EXPECT_NE(eval_help.out.find("--protocol"), std::string::npos) << eval_help.out;
  EXPECT_NE(eval_help.out.find("--set"), std::string::npos);
}

TEST(CrowdrlCliTest, VersionNamesTheReleaseTheCommitAndTheLibraries) {
  const CommandResult r = RunCrowdrl({"--version"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::string> lines = absl::StrSplit(r.out, '\n', absl::SkipEmpty());
  ASSERT_EQ(lines.size(), 2u) << r.out;
  std::smatch m;
  ASSERT_TRUE(std::regex_match(lines[0], m, std::regex(R"(crowdrl \d+\.\d+\.\d+ \(([^)]+)\))")))
      << lines[0];
  // Built from a checkout (as CI builds a clone): `git describe` names one of
  // its commits, "-dirty" when the tree had changes.
  if (std::filesystem::exists(testing::SourcePath(".git"))) {
    const std::string described = m[1].str();
    absl::string_view commit = described;
    absl::ConsumeSuffix(&commit, "-dirty");
    if (const size_t g = commit.rfind("-g"); g != absl::string_view::npos) {
      commit.remove_prefix(g + 2);
    }
    std::string out;
    EXPECT_EQ(testing::RunProgram({"git", "-C", testing::SourcePath("."), "cat-file", "-e",
                                   absl::StrCat(commit, "^{commit}")},
                                  "", &out),
              0)
        << m[1].str() << " is not a commit of this checkout";
  }
  EXPECT_TRUE(absl::StartsWith(lines[1], "LibTorch 1.")) << lines[1];
  EXPECT_NE(lines[1].find(", gRPC 1."), std::string::npos) << lines[1];
  EXPECT_NE(lines[1].find(", Protobuf 3."), std::string::npos) << lines[1];
}

TEST(CrowdrlCliTest, EveryCommandAndFlagIsDocumentedInCliMd) {
  const std::string doc = testing::ReadFileOrDie(testing::SourcePath("docs/cli.md"));
  // Every command `crowdrl --help` lists.
  const CommandResult overview = RunCrowdrl({"--help"});
  ASSERT_EQ(overview.exit_code, 0);
  std::vector<std::vector<std::string>> commands;
  bool in_list = false;
  for (absl::string_view line : absl::StrSplit(overview.out, '\n')) {
    if (line == "Commands:") {
      in_list = true;
    } else if (in_list && absl::StartsWith(line, "  ") && line.size() > 17) {
      // "  NAME  summary": two spaces at least after the padded name.
      const absl::string_view entry = line.substr(2);
      commands.push_back(absl::StrSplit(entry.substr(0, entry.find("  ")), ' '));
    } else if (in_list && line.empty() && !commands.empty()) {
      break;
    }
  }
  EXPECT_GE(commands.size(), 11u) << overview.out;
  for (const std::vector<std::string>& command : commands) {
    std::string name = absl::StrJoin(command, " ");
    EXPECT_NE(doc.find("## `crowdrl " + name + "`"), std::string::npos) << name;
    std::vector<std::string> args = command;
    args.push_back("--help");
    const CommandResult help = RunCrowdrl(args);
    ASSERT_EQ(help.exit_code, 0) << name;
    for (absl::string_view line : absl::StrSplit(help.out, '\n')) {
      if (!absl::StartsWith(line, "  --")) continue;
      const std::string flag(line.substr(2, line.find_first_of(" =", 2) - 2));
      EXPECT_NE(doc.find("`" + flag), std::string::npos)
          << flag << " of crowdrl " << name << " is missing from docs/cli.md";
    }
  }
}

TEST(CrowdrlCliTest, DescribePolicyPrintsSizesAndParameterCount) {
  const CommandResult crowdnav =
      RunCrowdrl({"config", "--describe_policy", "--set", "policy.kind=crowdnav"});
  ASSERT_EQ(crowdnav.exit_code, 0) << crowdnav.err;
  EXPECT_NE(crowdnav.out.find("parameters: 2502021"), std::string::npos) << crowdnav.out;
  EXPECT_NE(crowdnav.out.find("512, 8 heads"), std::string::npos) << crowdnav.out;
  EXPECT_EQ(RunCrowdrl({"config", "--describe_policy", "--set", "policy.kind=big"}).exit_code,
            2);
}

TEST(CrowdrlCliTest, BenchLearnerPrintsOneRowPerPolicy) {
  const CommandResult r = RunCrowdrl(
      {"bench", "learner", "--policies=lite", "--seconds=0.2", "--set", "ppo.num_envs=4",
       "--set", "ppo.num_steps=5", "--set", "env.human_num=5"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("| lite | 163077 | 4 x 5 |"), std::string::npos) << r.out;
  EXPECT_EQ(RunCrowdrl({"bench", "learner", "--seconds=0"}).exit_code, 2);
}

TEST(CrowdrlCliTest, ConfigPrintsEffectiveConfig) {
  const CommandResult r = RunCrowdrl({"config", "--set", "env.human_num=17"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("human_num: 17"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace crowdrl
