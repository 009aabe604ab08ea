#include "config/config.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "common/status_macros.h"
#include "config/enum_spelling.h"
#include "config/env_params.h"
#include "env/seeds.h"
#include "env/trajectory_predictor.h"
#include "google/protobuf/descriptor.h"
#include "google/protobuf/io/tokenizer.h"
#include "google/protobuf/text_format.h"

namespace crowdrl {
namespace {

namespace pb = ::google::protobuf;

std::string FieldNames(const pb::Descriptor* d) {
  std::vector<std::string> names;
  for (int i = 0; i < d->field_count(); ++i) names.push_back(d->field(i)->name());
  return absl::StrJoin(names, ", ");
}

// Collects the first parse error with its position and, for an unknown
// field, the valid names of that message.
class CollectingErrors final : public pb::io::ErrorCollector {
 public:
  explicit CollectingErrors(std::string source) : source_(std::move(source)) {}
  void AddError(int line, int column, const std::string& message) override {
    if (!first_.empty()) return;
    first_ = absl::StrCat(source_, ":", line + 1, ":", column + 1, ": ", message);
    // protobuf says: Message type "crowdrl.v1.EnvConfig" has no field named "x".
    const std::string marker = "Message type \"";
    const size_t at = message.find(marker);
    if (at != std::string::npos && absl::StrContains(message, "no field named")) {
      const size_t start = at + marker.size();
      const std::string type = message.substr(start, message.find('"', start) - start);
      if (const pb::Descriptor* d =
              pb::DescriptorPool::generated_pool()->FindMessageTypeByName(type)) {
        absl::StrAppend(&first_, " Valid fields: ", FieldNames(d), ".");
      }
    }
  }
  void AddWarning(int, int, const std::string&) override {}
  const std::string& first() const { return first_; }

 private:
  std::string source_;
  std::string first_;
};

// Upper bounds of validation: far beyond any real use, small enough that
// nothing derived from them overflows.
constexpr double kMaxTimeStep = 10;       // s
constexpr double kMaxTimeLimit = 1e5;     // s
constexpr double kMaxEpisodeSteps = 1e6;  // time_limit / time_step
constexpr double kMaxLength = 1e4;        // m
constexpr double kMaxRadius = 100;        // m
constexpr double kMaxSpeed = 100;         // m/s
constexpr double kMaxRewardScale = 1e3;   // any one reward weight, penalty or width
constexpr double kMaxSeconds = 86400;     // timeouts, back-offs, checkpoint interval
constexpr double kMaxEnvSteps = 1e13;

// Validation: records the first broken rule as "<path> must be <rule>, got <v>".
class Validator {
 public:
  void Positive(absl::string_view path, double v) { Rule(v > 0, path, "> 0", v); }
  void NonNegative(absl::string_view path, double v) { Rule(v >= 0, path, ">= 0", v); }
  void NonPositive(absl::string_view path, double v) { Rule(v <= 0, path, "<= 0", v); }
  void Finite(absl::string_view path, double v) { Rule(true, path, "finite", v); }
  // Upper bounds keep every later conversion (seconds to milliseconds, a
  // time limit to a step count, a radius to a crowd size) in range.
  void PositiveAtMost(absl::string_view path, double v, double hi) {
    Rule(v > 0 && v <= hi, path, absl::StrCat("in (0, ", hi, "]"), v);
  }
  void NonNegativeAtMost(absl::string_view path, double v, double hi) { InRange(path, v, 0, hi); }
  void NonPositiveAtLeast(absl::string_view path, double v, double lo) { InRange(path, v, lo, 0); }
  void Magnitude(absl::string_view path, double v, double hi) { InRange(path, v, -hi, hi); }
  // In [lo, hi], where lo is another field's value, named in the message.
  void FromFieldUpTo(absl::string_view path, double v, absl::string_view lo_path, double lo,
                     double hi) {
    Rule(v >= lo && v <= hi, path, absl::StrCat("in [", lo_path, ", ", hi, "]"), v);
  }
  void InRange(absl::string_view path, double v, double lo, double hi) {
    Rule(v >= lo && v <= hi, path, absl::StrCat("in [", lo, ", ", hi, "]"), v);
  }
  // A value the enum names, other than its unspecified 0 (proto3 keeps
  // unknown numbers, and an unset field is 0).
  template <typename E>
  void Known(absl::string_view path, E value) {
    if (!status_.ok()) return;
    const pb::EnumDescriptor* type = pb::GetEnumDescriptor<E>();
    if (IsSpecifiedEnum(type, static_cast<int>(value))) return;
    status_ = absl::InvalidArgumentError(
        absl::StrCat(path, " must be one of ", EnumSpellings(type), ", got ",
                     static_cast<int>(value) == 0 ? "unspecified" : EnumSpelling(value)));
  }
  void Rule(bool ok, absl::string_view path, absl::string_view rule, double v) {
    if (!status_.ok()) return;
    if (!std::isfinite(v)) {
      status_ = absl::InvalidArgumentError(
          absl::StrCat(path, " must be finite, got ", v));
    } else if (!ok) {
      status_ = absl::InvalidArgumentError(
          absl::StrCat(path, " must be ", rule, ", got ", v));
    }
  }
  void Fail(absl::string_view message) {
    if (status_.ok()) status_ = absl::InvalidArgumentError(message);
  }
  const absl::Status& status() const { return status_; }

 private:
  absl::Status status_;
};

}  // namespace

absl::string_view DefaultConfigText();  // defined in the generated file

absl::Status MergeConfigText(absl::string_view text, absl::string_view source,
                             v1::RunConfig* config) {
  CROWDRL_ASSIGN_OR_RETURN(const std::string named,
                           RewriteEnumSpellings(text, config->GetDescriptor(), source));
  CollectingErrors errors{std::string(source)};
  pb::TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  if (!parser.MergeFromString(named, config)) {
    return absl::InvalidArgumentError(errors.first().empty()
                                          ? absl::StrCat(source, ": parse error")
                                          : errors.first());
  }
  return absl::OkStatus();
}

absl::Status MergeConfigFile(const std::string& path, v1::RunConfig* config) {
  std::ifstream in(path);
  if (!in) {
    return absl::NotFoundError(absl::StrCat("cannot open config file ", path));
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  return MergeConfigText(buffer.str(), path, config);
}

absl::Status ApplyOverride(absl::string_view assignment, v1::RunConfig* config) {
  const size_t eq = assignment.find('=');
  if (eq == absl::string_view::npos || eq == 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--set expects path.to.field=value, got \"", assignment, "\""));
  }
  const std::string path(absl::StripAsciiWhitespace(assignment.substr(0, eq)));
  const std::string value(absl::StripAsciiWhitespace(assignment.substr(eq + 1)));
  pb::Message* message = config;
  const std::vector<std::string> parts = absl::StrSplit(path, '.');
  for (size_t i = 0; i < parts.size(); ++i) {
    const pb::Descriptor* d = message->GetDescriptor();
    const pb::FieldDescriptor* field = d->FindFieldByName(parts[i]);
    const std::string prefix = absl::StrJoin(parts.begin(), parts.begin() + i, ".");
    if (field == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--set ", path, ": unknown field \"", parts[i], "\"",
          prefix.empty() ? "" : absl::StrCat(" in ", prefix), "; valid fields: ",
          FieldNames(d)));
    }
    if (field->is_repeated()) {
      return absl::InvalidArgumentError(
          absl::StrCat("--set ", path, ": repeated fields cannot be set"));
    }
    const bool last = i + 1 == parts.size();
    if (field->type() == pb::FieldDescriptor::TYPE_MESSAGE) {
      if (last) {
        return absl::InvalidArgumentError(absl::StrCat(
            "--set ", path, " names a message; set one of its fields: ",
            FieldNames(field->message_type())));
      }
      message = message->GetReflection()->MutableMessage(message, field);
      continue;
    }
    if (!last) {
      return absl::InvalidArgumentError(
          absl::StrCat("--set ", path, ": ", parts[i], " is not a message"));
    }
    std::string unquoted = value;
    if (unquoted.size() >= 2 && unquoted.front() == '"' && unquoted.back() == '"') {
      unquoted = unquoted.substr(1, unquoted.size() - 2);
    }
    if (field->type() == pb::FieldDescriptor::TYPE_STRING) {
      message->GetReflection()->SetString(message, field, unquoted);
    } else if (field->type() == pb::FieldDescriptor::TYPE_ENUM) {
      const pb::EnumValueDescriptor* v = FindEnumSpelling(field->enum_type(), unquoted);
      if (v == nullptr || v->number() == 0) {
        return absl::InvalidArgumentError(absl::StrCat("--set ", path, " must be one of ",
                                                       EnumSpellings(field->enum_type()),
                                                       ", got \"", unquoted, "\""));
      }
      message->GetReflection()->SetEnum(message, field, v);
    } else if (value.empty() || !pb::TextFormat::ParseFieldValueFromString(value, field, message)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--set ", path, ": cannot parse \"", value, "\" as ",
          field->type_name()));
    }
  }
  return absl::OkStatus();
}

absl::Status ValidateRunConfig(const v1::RunConfig& c) {
  Validator v;
  const v1::EnvConfig& e = c.env();
  v.PositiveAtMost("env.time_step", e.time_step(), kMaxTimeStep);
  v.Rule(e.time_limit() > 1.0 && e.time_limit() <= kMaxTimeLimit, "env.time_limit",
         absl::StrCat("in (1, ", kMaxTimeLimit, "] (timeout at limit - 1)"), e.time_limit());
  if (e.time_step() > 0 && std::isfinite(e.time_limit())) {
    v.Rule(e.time_limit() / e.time_step() <= kMaxEpisodeSteps, "env.time_limit",
           absl::StrCat("at most ", kMaxEpisodeSteps, " steps of env.time_step"),
           e.time_limit());
  }
  v.Positive("env.goal_change_period", e.goal_change_period());
  if (e.time_step() > 0 && e.goal_change_period() > 0) {
    const double steps = e.goal_change_period() / e.time_step();
    v.Rule(std::fabs(steps - std::round(steps)) < 1e-9, "env.goal_change_period",
           absl::StrCat("a multiple of env.time_step (", e.time_step(), ")"),
           e.goal_change_period());
  }
  v.InRange("env.goal_change_chance", e.goal_change_chance(), 0, 1);
  v.Known("env.predictor", e.predictor());
  v.InRange("env.predict_steps", e.predict_steps(), 1, 20);
  v.PositiveAtMost("env.arena_size", e.arena_size(), kMaxLength);
  v.Rule(e.min_start_goal_dist() >= 0 &&
             e.min_start_goal_dist() < 2.0 * std::sqrt(2.0) * e.arena_size(),
         "env.min_start_goal_dist",
         "in [0, 2*sqrt(2)*env.arena_size) so a start-goal pair exists",
         e.min_start_goal_dist());
  v.PositiveAtMost("env.circle_radius", e.circle_radius(), kMaxLength);
  // Circle crossing places starts and goals on the circle with about 1.3 m
  // between neighbours; beyond that the redraws may never find room. (The
  // radius is clamped first so that the conversion stays in range.)
  const double circle = std::isnan(e.circle_radius())
                            ? 0.0
                            : std::clamp(e.circle_radius(), 0.0, kMaxLength);
  const int max_humans = static_cast<int>(2.0 * M_PI * circle / 1.3);
  v.InRange("env.human_num", e.human_num(), 0, max_humans);
  v.NonNegativeAtMost("env.spawn_noise", e.spawn_noise(), kMaxLength);
  v.NonNegativeAtMost("env.discomfort_dist", e.discomfort_dist(), kMaxLength);
  v.PositiveAtMost("env.goal_tolerance", e.goal_tolerance(), kMaxLength);
  v.PositiveAtMost("env.robot.radius", e.robot().radius(), kMaxRadius);
  v.PositiveAtMost("env.robot.v_pref", e.robot().v_pref(), kMaxSpeed);
  v.NonNegativeAtMost("env.robot.sensor_range", e.robot().sensor_range(), kMaxLength);
  const v1::HumanConfig& h = e.humans();
  v.PositiveAtMost("env.humans.radius", h.radius(), kMaxRadius);
  v.PositiveAtMost("env.humans.v_pref", h.v_pref(), kMaxSpeed);
  v.PositiveAtMost("env.humans.radius_min", h.radius_min(), kMaxRadius);
  v.FromFieldUpTo("env.humans.radius_max", h.radius_max(), "env.humans.radius_min",
                  h.radius_min(), kMaxRadius);
  v.PositiveAtMost("env.humans.v_pref_min", h.v_pref_min(), kMaxSpeed);
  v.FromFieldUpTo("env.humans.v_pref_max", h.v_pref_max(), "env.humans.v_pref_min",
                  h.v_pref_min(), kMaxSpeed);
  v.PositiveAtMost("env.humans.neighbor_dist", h.neighbor_dist(), kMaxLength);
  v.PositiveAtMost("env.humans.neighbor_dist_min", h.neighbor_dist_min(), kMaxLength);
  v.FromFieldUpTo("env.humans.neighbor_dist_max", h.neighbor_dist_max(),
                  "env.humans.neighbor_dist_min", h.neighbor_dist_min(), kMaxLength);
  v.PositiveAtMost("env.humans.time_horizon", h.time_horizon(), kMaxTimeLimit);
  v.NonNegativeAtMost("env.humans.safety_space", h.safety_space(), kMaxRadius);
  v.PositiveAtMost("env.humans.others_max_speed", h.others_max_speed(), kMaxSpeed);

  const v1::RewardConfig& r = c.reward();
  v.Known("reward.kind", r.kind());
  v.Magnitude("reward.success_reward", r.success_reward(), kMaxRewardScale);
  v.Magnitude("reward.timeout_reward", r.timeout_reward(), kMaxRewardScale);
  v.NonNegativeAtMost("reward.pred_radius", r.pred_radius(), kMaxRewardScale);
  v.NonPositiveAtLeast("reward.crowdnav.collision_penalty", r.crowdnav().collision_penalty(),
                       -kMaxRewardScale);
  v.NonNegativeAtMost("reward.crowdnav.danger_dist", r.crowdnav().danger_dist(), kMaxRewardScale);
  v.NonNegativeAtMost("reward.crowdnav.danger_penalty_factor", r.crowdnav().danger_penalty_factor(),
                      kMaxRewardScale);
  v.NonNegativeAtMost("reward.crowdnav.potential_factor", r.crowdnav().potential_factor(),
                      kMaxRewardScale);
  v.NonPositiveAtLeast("reward.crowdnav.pred_penalty", r.crowdnav().pred_penalty(),
                       -kMaxRewardScale);
  v.NonPositiveAtLeast("reward.tgrf.collision_penalty", r.tgrf().collision_penalty(),
                       -kMaxRewardScale);
  v.NonNegativeAtMost("reward.tgrf.intensity", r.tgrf().intensity(), kMaxRewardScale);
  v.Magnitude("reward.tgrf.mu", r.tgrf().mu(), kMaxRewardScale);
  v.PositiveAtMost("reward.tgrf.sigma", r.tgrf().sigma(), kMaxRewardScale);
  v.NonNegativeAtMost("reward.tgrf.zone", r.tgrf().zone(), kMaxRewardScale);
  v.NonNegativeAtMost("reward.tgrf.potential_factor", r.tgrf().potential_factor(), kMaxRewardScale);
  v.NonPositiveAtLeast("reward.tgrf.pred_penalty", r.tgrf().pred_penalty(), -kMaxRewardScale);
  const v1::AdaptiveReward& a = r.adaptive();
  v.PositiveAtMost("reward.adaptive.sigma", a.sigma(), kMaxRewardScale);
  v.NonNegativeAtMost("reward.adaptive.decay_rate", a.decay_rate(), kMaxRewardScale);
  v.NonPositiveAtLeast("reward.adaptive.collision_scale", a.collision_scale(), -kMaxRewardScale);
  v.NonNegativeAtMost("reward.adaptive.disc_weight", a.disc_weight(), kMaxRewardScale);
  v.NonNegativeAtMost("reward.adaptive.zone", a.zone(), kMaxRewardScale);
  v.NonNegativeAtMost("reward.adaptive.potential_factor", a.potential_factor(), kMaxRewardScale);
  v.Known("reward.adaptive.pred_mode", a.pred_mode());
  v.NonPositiveAtLeast("reward.adaptive.crowdnav_pred_penalty", a.crowdnav_pred_penalty(),
                       -kMaxRewardScale);
  v.NonPositiveAtLeast("reward.adaptive.collision_floor", a.collision_floor(), -kMaxRewardScale);

  const v1::EvalConfig& ev = c.eval();
  v.InRange("eval.cases", ev.cases(), 1, 1000);
  v.Known("eval.protocol", ev.protocol());
  v.InRange("eval.threads", ev.threads(), 0, 256);
  v.Known("eval.robot_policy", ev.robot_policy());
  if (ev.has_first_seed()) {
    // Held-out cases stay below the training seeds.
    v.Rule(static_cast<int64_t>(ev.first_seed()) + ev.cases() <= env::kTrainSeedBase,
           "eval.first_seed",
           absl::StrCat("<= ", env::kTrainSeedBase, " - eval.cases (training seeds start at ",
                        env::kTrainSeedBase, ")"),
           ev.first_seed());
  }

  v.Known("policy.kind", c.policy().kind());
  v.InRange("policy.init_log_std", c.policy().init_log_std(), -5, 2);
  const v1::PpoConfig& p = c.ppo();
  v.InRange("ppo.num_envs", p.num_envs(), 1, 4096);
  v.InRange("ppo.num_steps", p.num_steps(), 1, 10000);
  v.InRange("ppo.epochs", p.epochs(), 1, 100);
  v.InRange("ppo.minibatches", p.minibatches(), 1, p.num_envs() > 0 ? p.num_envs() : 1);
  if (p.num_envs() > 0 && p.minibatches() > 0) {
    v.Rule(p.num_envs() % p.minibatches() == 0, "ppo.minibatches",
           absl::StrCat("a divisor of ppo.num_envs (", p.num_envs(), ")"),
           p.minibatches());
  }
  v.InRange("ppo.clip_param", p.clip_param(), 0, 1);
  v.NonNegativeAtMost("ppo.value_loss_coef", p.value_loss_coef(), 1e3);
  v.NonNegativeAtMost("ppo.entropy_coef", p.entropy_coef(), 1e3);
  v.PositiveAtMost("ppo.max_grad_norm", p.max_grad_norm(), 1e6);
  v.InRange("ppo.gamma", p.gamma(), 0, 1);
  v.InRange("ppo.gae_lambda", p.gae_lambda(), 0, 1);
  v.PositiveAtMost("ppo.lr", p.lr(), 1);
  v.PositiveAtMost("ppo.adam_eps", p.adam_eps(), 1);
  v.Rule(p.max_ratio() > 1 && p.max_ratio() <= 1e6, "ppo.max_ratio", "in (1, 1e6]",
         p.max_ratio());
  v.Rule(p.total_env_steps() > 0 && p.total_env_steps() <= kMaxEnvSteps, "ppo.total_env_steps",
         absl::StrCat("in (0, ", kMaxEnvSteps, "]"), static_cast<double>(p.total_env_steps()));
  v.Rule(p.lr_decay_env_steps() >= 0 && p.lr_decay_env_steps() <= kMaxEnvSteps,
         "ppo.lr_decay_env_steps", absl::StrCat("in [0, ", kMaxEnvSteps, "] (0: total_env_steps)"),
         static_cast<double>(p.lr_decay_env_steps()));
  if (p.return_scaling()) {
    v.PositiveAtMost("ppo.return_scaling_clip", p.return_scaling_clip(), 1e6);
  }
  v.InRange("ppo.update_threads", p.update_threads(), 0, 64);
  v.Known("ppo.matmul_precision", p.matmul_precision());
  v.InRange("checkpoint.keep_last", c.checkpoint().keep_last(), 1, 1000);
  v.NonNegativeAtMost("checkpoint.every_updates", c.checkpoint().every_updates(), 1e9);
  v.NonNegativeAtMost("checkpoint.every_seconds", c.checkpoint().every_seconds(), kMaxSeconds);
  v.InRange("checkpoint.best_window", c.checkpoint().best_window(), 0, 100000);
  const v1::CheckpointConfig& ck = c.checkpoint();
  v.NonNegativeAtMost("checkpoint.validate_every_updates", ck.validate_every_updates(), 1e9);
  if (ck.validate_every_updates() > 0) {
    v.InRange("checkpoint.validation_cases", ck.validation_cases(), 1, env::kMaxTestCases);
    const int64_t first = FirstValidationSeed(ck);
    // Below the test cases' whole range [1425, 2425), so the checkpoint
    // chosen on them is never chosen on a test case, whatever eval.cases.
    const int64_t end = first + ck.validation_cases();
    v.Rule(end <= env::kTestSeedBase, "checkpoint.validation_first_seed",
           absl::StrCat("<= ", env::kTestSeedBase,
                        " - checkpoint.validation_cases (the test cases' seeds start at ",
                        env::kTestSeedBase, ")"),
           static_cast<double>(first));
  }
  const v1::DistributedConfig& d = c.distributed();
  v.Known("distributed.mode", d.mode());
  v.InRange("distributed.max_policy_lag", d.max_policy_lag(), 0, 1000);
  v.InRange("distributed.envs_per_actor", d.envs_per_actor(), 1, env::kMaxEnvsPerActor);
  v.InRange("distributed.queue_capacity", d.queue_capacity(), 1, 100000);
  v.InRange("distributed.credits", d.credits(), 1, 1000);
  v.InRange("distributed.max_message_bytes", static_cast<double>(d.max_message_bytes()),
            1 << 20, 2147483647.0);
  v.PositiveAtMost("distributed.reconnect_initial_s", d.reconnect_initial_s(), kMaxSeconds);
  v.FromFieldUpTo("distributed.reconnect_max_s", d.reconnect_max_s(),
                  "distributed.reconnect_initial_s", d.reconnect_initial_s(), kMaxSeconds);
  v.PositiveAtMost("distributed.rpc_timeout_s", d.rpc_timeout_s(), kMaxSeconds);
  CROWDRL_RETURN_IF_ERROR(v.status());
  // Last, when everything else holds: a gst model is loaded (once per
  // process) and checked against the env it will serve.
  if (e.predictor() == v1::EnvConfig::GST) return env::PredictorFor(ToEnvParams(e)).status();
  return absl::OkStatus();
}

absl::StatusOr<v1::RunConfig> LoadRunConfig(
    const std::string& path, const std::vector<std::string>& overrides) {
  v1::RunConfig config;
  CROWDRL_RETURN_IF_ERROR(
      MergeConfigText(DefaultConfigText(), "<embedded default>", &config));
  if (!path.empty()) CROWDRL_RETURN_IF_ERROR(MergeConfigFile(path, &config));
  return OverrideRunConfig(std::move(config), overrides);
}

absl::StatusOr<v1::RunConfig> ReadWrittenConfig(const std::string& path) {
  v1::RunConfig config;
  CROWDRL_RETURN_IF_ERROR(MergeConfigFile(path, &config));
  FillFieldsAddedLater(&config);
  return config;
}

void FillFieldsAddedLater(v1::RunConfig* config) {
  v1::PpoConfig* ppo = config->mutable_ppo();
  if (ppo->matmul_precision() == v1::PpoConfig::MATMUL_PRECISION_UNSPECIFIED) {
    ppo->set_matmul_precision(v1::PpoConfig::F32);  // 2026-12-25
  }
}

absl::StatusOr<v1::RunConfig> OverrideRunConfig(
    v1::RunConfig config, const std::vector<std::string>& overrides) {
  for (const std::string& o : overrides) {
    CROWDRL_RETURN_IF_ERROR(ApplyOverride(o, &config));
  }
  CROWDRL_RETURN_IF_ERROR(ValidateRunConfig(config));
  return config;
}

namespace {

// Enum values as their quoted spelling (`kind: "lite"`), as config files
// write them.
class SpellingPrinter final : public pb::TextFormat::FastFieldValuePrinter {
 public:
  void PrintEnum(int32_t value, const std::string& name,
                 pb::TextFormat::BaseTextGenerator* out) const override {
    if (name.empty()) {
      out->PrintString(absl::StrCat(value));  // a number the enum lacks
    } else {
      out->PrintString(absl::StrCat("\"", absl::AsciiStrToLower(name), "\""));
    }
  }
};

// Every field, the zeros, falses and empty strings too (stock text format
// leaves those out): a printed config is read back by merging it onto the
// embedded default (`--config`, a grid's base config, ship_model.sh), and a
// left-out `linear_lr_decay: false` would come back as the default's true.
// Fields with presence (proto3 `optional`) only when set.
void PrintEveryField(const pb::TextFormat::Printer& printer, const pb::Message& m,
                     const std::string& indent, std::string* out) {
  const pb::Descriptor* d = m.GetDescriptor();
  const pb::Reflection* r = m.GetReflection();
  std::vector<const pb::FieldDescriptor*> fields;
  for (int i = 0; i < d->field_count(); ++i) fields.push_back(d->field(i));
  std::sort(fields.begin(), fields.end(),
            [](const auto* a, const auto* b) { return a->number() < b->number(); });
  for (const pb::FieldDescriptor* f : fields) {
    const bool message = f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE;
    // One value of f: element `index` of a repeated field, -1 otherwise.
    const auto print = [&](int index) {
      if (message) {
        absl::StrAppend(out, indent, f->name(), " {\n");
        PrintEveryField(printer,
                        index < 0 ? r->GetMessage(m, f) : r->GetRepeatedMessage(m, f, index),
                        indent + "  ", out);
        absl::StrAppend(out, indent, "}\n");
      } else {
        std::string value;
        printer.PrintFieldValueToString(m, f, index, &value);
        absl::StrAppend(out, indent, f->name(), ": ", value, "\n");
      }
    };
    if (f->is_repeated()) {
      for (int i = 0; i < r->FieldSize(m, f); ++i) print(i);
    } else if (message || !f->has_presence() || r->HasField(m, f)) {
      print(-1);
    }
  }
}

}  // namespace

std::string ConfigToText(const v1::RunConfig& config) {
  pb::TextFormat::Printer printer;
  printer.SetDefaultFieldValuePrinter(new SpellingPrinter);
  std::string out;
  PrintEveryField(printer, config, "", &out);
  return out;
}

uint32_t FirstEvalSeed(const v1::EvalConfig& config) {
  return config.has_first_seed() ? config.first_seed() : env::kTestSeedBase;
}

uint32_t FirstValidationSeed(const v1::CheckpointConfig& config) {
  return config.has_validation_first_seed() ? config.validation_first_seed()
                                            : env::kValidationSeedBase;
}

}  // namespace crowdrl
