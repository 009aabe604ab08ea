// Tests for config/config.h: defaults, files, --set overrides, validation
// messages, enum spellings, and the conversion to env/ parameters.
#include "config/config.h"
#include "config/env_params.h"

#include "google/protobuf/descriptor.h"
#include "gtest/gtest.h"
#include "tests/test_util.h"

namespace crowdrl {
namespace {

TEST(ConfigTest, EmbeddedDefaultIsCompleteAndValid) {
  const auto config = LoadRunConfig("", {});
  ASSERT_TRUE(config.ok()) << config.status();
  // The quick start: 5 humans, lr 1e-3 decaying, return scaling, 400 k steps
  // (the paper's settings are configs/paper/).
  EXPECT_EQ(config->env().human_num(), 5);
  EXPECT_DOUBLE_EQ(config->ppo().lr(), 1e-3);
  EXPECT_TRUE(config->ppo().linear_lr_decay());
  EXPECT_TRUE(config->ppo().return_scaling());
  EXPECT_EQ(config->ppo().total_env_steps(), 400000);
  EXPECT_EQ(config->env().predictor(), v1::EnvConfig::CONST_VEL);
  EXPECT_EQ(config->reward().kind(), v1::RewardConfig::CROWDNAV);
  EXPECT_DOUBLE_EQ(config->reward().adaptive().sigma(), 8.0);
  EXPECT_DOUBLE_EQ(config->reward().adaptive().decay_rate(), 0.1);
  // The embedded text sets every scalar the env reads: converting gives the
  // same parameters as env/'s own defaults.
  const env::EnvParams p = ToEnvParams(config->env());
  const env::EnvParams d;
  EXPECT_EQ(p.human_num, 5);
  EXPECT_EQ(d.human_num, 20);  // env/'s own default is CrowdNav++'s crowd
  EXPECT_DOUBLE_EQ(p.circle_radius, d.circle_radius);
  EXPECT_DOUBLE_EQ(p.humans.safety_space, d.humans.safety_space);
  EXPECT_DOUBLE_EQ(p.humans.neighbor_dist_min, d.humans.neighbor_dist_min);
  EXPECT_EQ(p.crowdnav_quirks, d.crowdnav_quirks);
  const env::RewardParams r = ToRewardParams(config->reward());
  const env::RewardParams rd;
  EXPECT_DOUBLE_EQ(r.crowdnav.collision_penalty, rd.crowdnav.collision_penalty);
  EXPECT_DOUBLE_EQ(r.tgrf.intensity, rd.tgrf.intensity);
  EXPECT_DOUBLE_EQ(r.adaptive.disc_weight, rd.adaptive.disc_weight);
  EXPECT_DOUBLE_EQ(r.pred_radius, rd.pred_radius);
}

TEST(ConfigTest, SetOverridesNestedScalarsInOrder) {
  const auto config = LoadRunConfig(
      "", {"env.human_num=30", "reward.kind=adaptive",
           "reward.adaptive.sigma=2", "env.randomize_attributes=false",
           "env.predictor=\"truth\"", "env.human_num=25"});
  ASSERT_TRUE(config.ok()) << config.status();
  EXPECT_EQ(config->env().human_num(), 25);
  EXPECT_EQ(config->reward().kind(), v1::RewardConfig::ADAPTIVE);
  EXPECT_DOUBLE_EQ(config->reward().adaptive().sigma(), 2.0);
  EXPECT_FALSE(config->env().randomize_attributes());
  EXPECT_EQ(config->env().predictor(), v1::EnvConfig::TRUTH);
  EXPECT_EQ(ToRewardParams(config->reward()).kind, env::RewardKind::kAdaptive);
  EXPECT_EQ(ToEnvParams(config->env()).predictor, env::Predictor::kTruth);
}

TEST(ConfigTest, RejectsUnknownFieldWithValidNames) {
  const auto config = LoadRunConfig("", {"env.humans_num=3"});
  ASSERT_EQ(config.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(config.status().message().find("human_num"), std::string::npos)
      << config.status();
}

TEST(ConfigTest, RejectsBadValuesNamingFieldRuleAndValue) {
  EXPECT_EQ(LoadRunConfig("", {"reward.adaptive.sigma=-1"}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(LoadRunConfig("", {"reward.adaptive.sigma=-1"}).status().message(),
            "reward.adaptive.sigma must be in (0, 1000], got -1");
  EXPECT_EQ(LoadRunConfig("", {"env.human_num=abc"}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(LoadRunConfig("", {"reward.kind=sparse"}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(LoadRunConfig("", {"env.goal_change_period=0.3"}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(LoadRunConfig("", {"env"}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(LoadRunConfig("", {"env=3"}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(LoadRunConfig("", {"env.human_num=42"}).status().message(),
            "env.human_num must be in [0, 41], got 42");
  EXPECT_TRUE(LoadRunConfig("", {"env.human_num=41"}).ok());
  EXPECT_EQ(LoadRunConfig("", {"env.time_step=nan"}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

// Values that would overflow a later conversion are refused with a range
// that makes sense (they were accepted, or refused with "[0, -2.14748e+09]").
TEST(ConfigTest, HugeValuesAreRefusedBeforeTheyOverflow) {
  EXPECT_EQ(LoadRunConfig("", {"distributed.rpc_timeout_s=1e300"}).status().message(),
            "distributed.rpc_timeout_s must be in (0, 86400], got 1e+300");
  EXPECT_EQ(LoadRunConfig("", {"env.time_limit=3e9"}).status().message(),
            "env.time_limit must be in (1, 100000] (timeout at limit - 1), got 3e+09");
  // Within the limit in seconds but not in steps of 0.05 s; fine in 1 s steps.
  EXPECT_EQ(LoadRunConfig("", {"env.time_limit=1e5", "env.time_step=0.05"}).status().message(),
            "env.time_limit must be at most 1e+06 steps of env.time_step, got 100000");
  EXPECT_TRUE(
      LoadRunConfig("", {"env.time_limit=1e5", "env.time_step=1", "env.goal_change_period=5"})
          .ok());
  EXPECT_EQ(LoadRunConfig("", {"env.circle_radius=1e9"}).status().message(),
            "env.circle_radius must be in (0, 10000], got 1e+09");
  EXPECT_EQ(LoadRunConfig("", {"distributed.reconnect_max_s=1e12"}).status().message(),
            "distributed.reconnect_max_s must be in [distributed.reconnect_initial_s, 86400], "
            "got 1e+12");
  EXPECT_EQ(LoadRunConfig("", {"reward.crowdnav.collision_penalty=-1e9"}).status().message(),
            "reward.crowdnav.collision_penalty must be in [-1000, 0], got -1e+09");
  EXPECT_EQ(LoadRunConfig("", {"ppo.total_env_steps=9000000000000000000"}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(LoadRunConfig("", {"env.robot.v_pref=1e30"}).status().message(),
            "env.robot.v_pref must be in (0, 100], got 1e+30");
}

TEST(ConfigTest, EvalFirstSeedDrawsHeldOutCasesBelowTheTrainingSeeds) {
  const auto unset = LoadRunConfig("", {});
  ASSERT_TRUE(unset.ok());
  EXPECT_FALSE(unset->eval().has_first_seed());
  EXPECT_EQ(FirstEvalSeed(unset->eval()), 1425u);  // the test cases
  const auto validation = LoadRunConfig("", {"eval.first_seed=425"});
  ASSERT_TRUE(validation.ok()) << validation.status();
  EXPECT_EQ(FirstEvalSeed(validation->eval()), 425u);
  // 1925 + 500 = 2425 is the first training seed: the last allowed set.
  EXPECT_TRUE(LoadRunConfig("", {"eval.first_seed=1925"}).ok());
  EXPECT_EQ(LoadRunConfig("", {"eval.first_seed=1926"}).status().message(),
            "eval.first_seed must be <= 2425 - eval.cases (training seeds start at 2425), "
            "got 1926");
}

TEST(ConfigTest, ValidationCasesStayBelowTheTestCases) {
  const auto config = LoadRunConfig("", {});
  ASSERT_TRUE(config.ok());
  EXPECT_EQ(config->checkpoint().validate_every_updates(), 100);
  EXPECT_EQ(config->checkpoint().validation_cases(), 200);
  EXPECT_FALSE(config->checkpoint().has_validation_first_seed());
  EXPECT_EQ(FirstValidationSeed(config->checkpoint()), 425u);
  EXPECT_EQ(LoadRunConfig("", {"checkpoint.validation_cases=0"}).status().message(),
            "checkpoint.validation_cases must be in [1, 1000], got 0");
  // Off: the cases are not looked at.
  EXPECT_TRUE(
      LoadRunConfig("", {"checkpoint.validate_every_updates=0", "checkpoint.validation_cases=0"})
          .ok());
  // 1225 + 200 = 1425, the first test case: the last allowed set.
  EXPECT_TRUE(LoadRunConfig("", {"checkpoint.validation_first_seed=1225"}).ok());
  EXPECT_EQ(LoadRunConfig("", {"checkpoint.validation_first_seed=1226"}).status().message(),
            "checkpoint.validation_first_seed must be <= 1425 - checkpoint.validation_cases "
            "(the test cases' seeds start at 1425), got 1226");
  EXPECT_FALSE(LoadRunConfig("", {"checkpoint.validation_first_seed=2000"}).ok());
  const auto thousand =
      LoadRunConfig("", {"checkpoint.validation_first_seed=0", "checkpoint.validation_cases=1000"});
  EXPECT_TRUE(thousand.ok()) << thousand.status();
  // A checkpoint can be evaluated on its own validation cases.
  EXPECT_TRUE(LoadRunConfig("", {"eval.first_seed=425"}).ok());
}

TEST(ConfigTest, ReturnScalingAndBestWindowAreValidated) {
  const auto config = LoadRunConfig("", {});
  ASSERT_TRUE(config.ok());
  EXPECT_DOUBLE_EQ(config->ppo().return_scaling_clip(), 10.0);
  EXPECT_EQ(config->checkpoint().best_window(), 100);
  EXPECT_EQ(LoadRunConfig("", {"ppo.return_scaling=true", "ppo.return_scaling_clip=0"})
                .status()
                .message(),
            "ppo.return_scaling_clip must be in (0, 1e+06], got 0");
  EXPECT_EQ(LoadRunConfig("", {"checkpoint.best_window=-1"}).status().message(),
            "checkpoint.best_window must be in [0, 100000], got -1");
}

TEST(ConfigTest, FileErrorsNameTheFileLineAndValidFields) {
  const std::string dir = testing::MakeTempDir("config");
  const std::string path = dir + "/bad.textproto";
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs("env {\n  humnas: 3\n}\n", f);
    std::fclose(f);
  }
  const auto config = LoadRunConfig(path, {});
  ASSERT_EQ(config.status().code(), absl::StatusCode::kInvalidArgument);
  const std::string message(config.status().message());
  EXPECT_NE(message.find(path + ":2:"), std::string::npos) << message;
  EXPECT_NE(message.find("human_num"), std::string::npos) << message;
  EXPECT_EQ(LoadRunConfig(dir + "/missing.textproto", {}).status().code(),
            absl::StatusCode::kNotFound);
}

// A printed config is read back onto the embedded default (--config, a
// grid's base config, ship_model.sh): falses and zeros must survive that,
// not come back as the default's values (the default decays the lr and
// scales returns; a grid of constant-lr cells once ran them decaying).
TEST(ConfigTest, PrintedConfigReadOntoTheDefaultKeepsFalsesAndZeros) {
  const auto config = LoadRunConfig("", {"ppo.linear_lr_decay=false", "ppo.return_scaling=false",
                                         "ppo.update_threads=0", "eval.first_seed=0"});
  ASSERT_TRUE(config.ok()) << config.status();
  const std::string dir = testing::MakeTempDir("printed");
  const std::string path = dir + "/config.textproto";
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs(ConfigToText(*config).c_str(), f);
    std::fclose(f);
  }
  const auto read = LoadRunConfig(path, {});
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_FALSE(read->ppo().linear_lr_decay());
  EXPECT_FALSE(read->ppo().return_scaling());
  EXPECT_EQ(read->ppo().update_threads(), 0);
  EXPECT_TRUE(read->eval().has_first_seed());  // optional: set, to 0
  EXPECT_EQ(read->SerializeAsString(), config->SerializeAsString());
  // An unset optional field stays unset.
  EXPECT_FALSE(read->checkpoint().has_validation_first_seed());
}

// A config file as crowdrl wrote it before ConfigToText printed every field:
// its left-out false reads back as false, where --config would take the
// default's true; nothing is validated (a zero lr is reported, not refused).
TEST(ConfigTest, WrittenConfigReadsOntoAnEmptyMessage) {
  const std::string path = testing::MakeTempDir("written") + "/config.textproto";
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs("policy { kind: \"lite\" }\nppo { lr: 0 total_env_steps: 400 }\n", f);
    std::fclose(f);
  }
  const auto written = ReadWrittenConfig(path);
  ASSERT_TRUE(written.ok()) << written.status();
  EXPECT_EQ(written->policy().kind(), v1::PolicyConfig::LITE);
  EXPECT_EQ(written->ppo().total_env_steps(), 400);
  EXPECT_FALSE(written->ppo().linear_lr_decay());
  EXPECT_EQ(written->env().human_num(), 0);
  const auto onto_default = LoadRunConfig(path, {"ppo.lr=1e-4"});
  ASSERT_TRUE(onto_default.ok()) << onto_default.status();
  EXPECT_TRUE(onto_default->ppo().linear_lr_decay());  // the default's
  EXPECT_FALSE(ReadWrittenConfig(path + ".missing").ok());
  // A field added after the file was written gets what runs had before it.
  EXPECT_EQ(written->ppo().matmul_precision(), v1::PpoConfig::F32);
}

// A person's config cannot leave ppo.matmul_precision unspecified (only
// files written before the field existed are filled in, as f32).
TEST(ConfigTest, MatmulPrecisionIsNamedOrRefused) {
  const auto bf16 = LoadRunConfig("", {"ppo.matmul_precision=bf16"});
  ASSERT_TRUE(bf16.ok()) << bf16.status();
  EXPECT_EQ(bf16->ppo().matmul_precision(), v1::PpoConfig::BF16);
  EXPECT_EQ(LoadRunConfig("", {"ppo.matmul_precision=fp8"}).status().code(),
            absl::StatusCode::kInvalidArgument);
  v1::RunConfig unset = *bf16;
  unset.mutable_ppo()->set_matmul_precision(v1::PpoConfig::MATMUL_PRECISION_UNSPECIFIED);
  EXPECT_EQ(ValidateRunConfig(unset).code(), absl::StatusCode::kInvalidArgument);
  FillFieldsAddedLater(&unset);
  EXPECT_EQ(unset.ppo().matmul_precision(), v1::PpoConfig::F32);
}

TEST(ConfigTest, PrintedConfigParsesBackToTheSameMessage) {
  const auto config = LoadRunConfig("", {"env.human_num=13"});
  ASSERT_TRUE(config.ok());
  v1::RunConfig round_trip;
  CROWDRL_ASSERT_OK(MergeConfigText(ConfigToText(*config), "printed", &round_trip));
  EXPECT_EQ(round_trip.SerializeAsString(), config->SerializeAsString());
}

// Enum fields: today's quoted spellings, unquoted ones and the value names
// all parse to the same value; crowdrl writes the quoted spelling back.
TEST(ConfigEnumTest, EverySpellingOfAnEnumFieldParsesToTheSameValue) {
  for (const char* text :
       {"policy { kind: \"dsrnn\" }", "policy { kind: dsrnn }", "policy { kind: DSRNN }",
        "policy: < kind: 'dsrnn' >", "policy {\n  kind:\"dsrnn\"  # a comment\n}\n"}) {
    v1::RunConfig c;
    CROWDRL_ASSERT_OK(MergeConfigText(text, "t", &c));
    EXPECT_EQ(c.policy().kind(), v1::PolicyConfig::DSRNN) << text;
  }
  const auto config = LoadRunConfig(
      "", {"policy.kind=crowdnav", "env.predictor=\"gst\"", "env.predictor=CONST_VEL",
           "distributed.mode=async", "eval.protocol=crowdnav", "eval.robot_policy=orca",
           "reward.kind=tgrf", "reward.adaptive.pred_mode=equation"});
  ASSERT_TRUE(config.ok()) << config.status();
  EXPECT_EQ(config->policy().kind(), v1::PolicyConfig::CROWDNAV);
  EXPECT_EQ(config->env().predictor(), v1::EnvConfig::CONST_VEL);
  EXPECT_EQ(config->distributed().mode(), v1::DistributedConfig::ASYNC);
  EXPECT_EQ(config->eval().protocol(), v1::EvalConfig::CROWDNAV);
  EXPECT_EQ(config->eval().robot_policy(), v1::EvalConfig::ORCA);
  EXPECT_EQ(config->reward().kind(), v1::RewardConfig::TGRF);
  EXPECT_EQ(config->reward().adaptive().pred_mode(), v1::AdaptiveReward::EQUATION);
  const std::string text = ConfigToText(*config);
  for (const char* line : {"kind: \"crowdnav\"", "predictor: \"const_vel\"", "mode: \"async\"",
                           "protocol: \"crowdnav\"", "robot_policy: \"orca\"", "kind: \"tgrf\"",
                           "pred_mode: \"equation\""}) {
    EXPECT_NE(text.find(line), std::string::npos) << line << " not in\n" << text;
  }
}

TEST(ConfigEnumTest, OnlyEnumFieldsAreRewritten) {
  v1::RunConfig c;
  // A string field keeps "lite" and "LITE" as written; an enum's spelling in
  // a comment or a string value is not touched; a tab keeps columns right.
  CROWDRL_ASSERT_OK(MergeConfigText(
      "env {\n\tpredictor_model: \"const_vel\"  # predictor: \"x\"\n\tpredictor: truth\n}\n"
      "policy { init_checkpoint: 'LITE' kind: \"lite\" }",
      "t", &c));
  EXPECT_EQ(c.env().predictor_model(), "const_vel");
  EXPECT_EQ(c.env().predictor(), v1::EnvConfig::TRUTH);
  EXPECT_EQ(c.policy().init_checkpoint(), "LITE");
  EXPECT_EQ(c.policy().kind(), v1::PolicyConfig::LITE);
  // protobuf's own error after a rewritten value points where it did.
  const absl::Status quoted = MergeConfigText("policy { kind: \"lite\" knd: 1 }", "f", &c);
  const absl::Status named = MergeConfigText("policy { kind: LITE   knd: 1 }", "f", &c);
  EXPECT_NE(quoted.message().find("f:1:26: "), std::string::npos) << quoted;
  EXPECT_EQ(quoted.message(), named.message());
}

TEST(ConfigEnumTest, UnknownSpellingsAndValuesNameTheFieldAndTheChoices) {
  v1::RunConfig c;
  EXPECT_EQ(
      MergeConfigText("ppo { lr: 1 }\npolicy {\n  kind: \"lightweight\"\n}", "x.textproto", &c)
          .message(),
      "x.textproto:3:9: policy.kind must be one of lite, crowdnav, dsrnn, got "
      "\"lightweight\"");
  EXPECT_EQ(LoadRunConfig("", {"env.predictor=constvel"}).status().message(),
            "--set env.predictor must be one of none, const_vel, truth, gst, got \"constvel\"");
  // The unspecified 0 is not a choice, whichever way it is written.
  EXPECT_EQ(LoadRunConfig("", {"distributed.mode=mode_unspecified"}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(LoadRunConfig("", {"distributed.mode=MODE_UNSPECIFIED"}).status().code(),
            absl::StatusCode::kInvalidArgument);
  // Numbers: proto3 keeps one the enum lacks; validation refuses it and 0.
  auto config = LoadRunConfig("", {});
  ASSERT_TRUE(config.ok());
  CROWDRL_ASSERT_OK(MergeConfigText("reward { kind: 7 }", "n", &*config));
  EXPECT_EQ(ValidateRunConfig(*config).message(),
            "reward.kind must be one of crowdnav, tgrf, adaptive, got unknown(7)");
  config->mutable_eval()->set_robot_policy(v1::EvalConfig::ROBOT_POLICY_UNSPECIFIED);
  config->mutable_reward()->set_kind(v1::RewardConfig::ADAPTIVE);
  EXPECT_EQ(ValidateRunConfig(*config).message(),
            "eval.robot_policy must be one of zero, goal, orca, got unspecified");
}

}  // namespace
}  // namespace crowdrl

namespace crowdrl {
namespace {

void LeafPaths(const google::protobuf::Descriptor* d, const std::string& prefix,
               std::vector<std::string>* out) {
  for (int i = 0; i < d->field_count(); ++i) {
    const google::protobuf::FieldDescriptor* f = d->field(i);
    const std::string path = prefix.empty() ? f->name() : prefix + "." + f->name();
    if (f->message_type() != nullptr) {
      LeafPaths(f->message_type(), path, out);
    } else {
      out->push_back(path);
    }
  }
}

TEST(ConfigDocsTest, EveryFieldIsDocumentedInConfigMd) {
  const std::string doc = testing::ReadFileOrDie(testing::SourcePath("docs/config.md"));
  std::vector<std::string> paths;
  LeafPaths(v1::RunConfig::descriptor(), "", &paths);
  ASSERT_GT(paths.size(), 50u);
  for (const std::string& p : paths) {
    EXPECT_NE(doc.find("| `" + p + "` |"), std::string::npos)
        << p << " is missing from docs/config.md";
  }
}

}  // namespace
}  // namespace crowdrl
