// Conformance of every shipped config under configs/: it loads and
// validates, its observations are finite, its episodes end by the time limit,
// and the same seed replays the same episode.
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>

#include "config/config.h"
#include "config/env_params.h"
#include "env/crowd_env.h"
#include "env/robot_policy.h"
#include "gtest/gtest.h"
#include "predictor/gst_predictor.h"
#include "tests/test_util.h"

namespace crowdrl {
namespace {

// The gst rows name the shipped model relative to the repository, as a user
// runs them: run from there, with the predictor's loader installed as
// crowdrl's main does.
class FromTheRepository : public ::testing::Environment {
 public:
  void SetUp() override {
    std::filesystem::current_path(testing::SourcePath("."));
    predictor::RegisterGstPredictorLoader();
  }
};
const auto* const kFromTheRepository =
    ::testing::AddGlobalTestEnvironment(new FromTheRepository());

std::vector<std::string> ShippedConfigs() {
  std::vector<std::string> out;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(
           testing::SourcePath("configs"))) {
    if (entry.path().extension() == ".textproto") out.push_back(entry.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

struct Replay {
  double episode_return = 0.0;
  int steps = 0;
  env::Outcome outcome = env::Outcome::kNothing;
};

Replay RunEpisode(const v1::RunConfig& config, uint32_t seed, const char* policy_name) {
  env::CrowdEnv env(ToEnvParams(config.env()), ToRewardParams(config.reward()));
  std::unique_ptr<env::RobotPolicy> policy =
      std::move(env::MakeRobotPolicy(policy_name)).value();
  env.Reset(seed);
  policy->Reset(env);
  const int limit = static_cast<int>(config.env().time_limit() / config.env().time_step());
  Replay r;
  for (int step = 0; step <= limit && !env.done(); ++step) {
    for (float v : env.observation()) {
      EXPECT_TRUE(std::isfinite(v)) << "seed " << seed << " step " << step;
    }
    const env::StepResult s = env.Step(policy->Act(env));
    EXPECT_TRUE(std::isfinite(s.reward));
    ++r.steps;
  }
  EXPECT_TRUE(env.done()) << "episode did not end by the time limit";
  EXPECT_LE(r.steps, limit);
  r.episode_return = env.episode().episode_return;
  r.outcome = env.episode().outcome;
  return r;
}

TEST(ConfigsConformanceTest, EveryShippedConfigRunsFiniteBoundedDeterministic) {
  const std::vector<std::string> files = ShippedConfigs();
  ASSERT_GE(files.size(), 5u);
  for (const std::string& file : files) {
    SCOPED_TRACE(file);
    const auto config = LoadRunConfig(file, {});
    ASSERT_TRUE(config.ok()) << config.status();
    for (const char* policy : {"zero", "goal", "orca"}) {
      for (uint32_t seed : {1425u, 2425u}) {
        const Replay a = RunEpisode(*config, seed, policy);
        const Replay b = RunEpisode(*config, seed, policy);
        EXPECT_EQ(a.steps, b.steps);
        EXPECT_EQ(a.episode_return, b.episode_return);
        EXPECT_EQ(a.outcome, b.outcome);
      }
    }
  }
}

// The paper rows keep the paper's world and PPO whatever the embedded
// default (a 5-human quick start with lr 1e-3, decay and return scaling).
TEST(ConfigsConformanceTest, PaperConfigsSetThePapersCrowdAndPpo) {
  int paper = 0;
  for (const std::string& path : ShippedConfigs()) {
    if (path.find("/configs/paper/") == std::string::npos) continue;
    ++paper;
    const auto config = LoadRunConfig(path, {});
    ASSERT_TRUE(config.ok()) << path << ": " << config.status();
    EXPECT_EQ(config->env().human_num(), 20) << path;
    EXPECT_DOUBLE_EQ(config->ppo().lr(), 4e-5) << path;
    EXPECT_FALSE(config->ppo().linear_lr_decay()) << path;
    EXPECT_FALSE(config->ppo().return_scaling()) << path;
    EXPECT_EQ(config->ppo().num_envs(), 16) << path;
    EXPECT_EQ(config->ppo().total_env_steps(), 20000000) << path;
  }
  EXPECT_GE(paper, 7);
}

// configs/crowdrl/<row>_10m.textproto is the recipe of the shipped model
// models/<row> where there is one: both resolve to the same config, field
// for field. The rows not shipped yet follow the same recipe rules (issue
// 37): the PPO and checkpoint settings of the shipped Const vel row.
TEST(ConfigsConformanceTest, RecipesAreTheShippedModelsConfigs) {
  int recipes = 0, shipped_recipes = 0;
  const auto rules = LoadRunConfig(
      testing::SourcePath("configs/crowdrl/constvel_hhattn_crowdnav_10m.textproto"), {});
  ASSERT_TRUE(rules.ok()) << rules.status();
  for (const std::string& path : ShippedConfigs()) {
    const size_t at = path.find("/configs/crowdrl/");
    if (at == std::string::npos) continue;
    ++recipes;
    const std::string name = path.substr(at + std::string("/configs/crowdrl/").size());
    const std::string row = name.substr(0, name.find("_10m.textproto"));
    const auto recipe = LoadRunConfig(path, {});
    ASSERT_TRUE(recipe.ok()) << path << ": " << recipe.status();
    const std::string model = testing::SourcePath("models/" + row + "/config.textproto");
    if (std::filesystem::exists(model)) {
      ++shipped_recipes;
      const auto shipped = LoadRunConfig(model, {});
      ASSERT_TRUE(shipped.ok()) << row << ": " << shipped.status();
      EXPECT_EQ(ConfigToText(*recipe), ConfigToText(*shipped)) << path;
    } else {
      EXPECT_EQ(recipe->ppo().DebugString(), rules->ppo().DebugString()) << path;
      EXPECT_EQ(recipe->checkpoint().DebugString(), rules->checkpoint().DebugString()) << path;
      EXPECT_EQ(recipe->env().human_num(), 20) << path;
    }
  }
  EXPECT_EQ(shipped_recipes, 4);
  EXPECT_GE(recipes, 9);
}

}  // namespace
}  // namespace crowdrl
