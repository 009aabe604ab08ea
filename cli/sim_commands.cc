// crowdrl sim scenario | sim rollout | sim orca, and crowdrl config.
#include <array>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "cli/commands.h"
#include "cli/flags.h"
#include "cli/output.h"
#include "common/csv.h"
#include "common/json_writer.h"
#include "common/status_macros.h"
#include "config/config.h"
#include "config/enum_spelling.h"
#include "config/env_params.h"
#include "env/crowd_env.h"
#include "env/orca_query.h"
#include "env/robot_policy.h"
#include "policy/policy.h"

namespace crowdrl::cli {
namespace {

// Assignments for the flags shared by scenario and rollout.
absl::StatusOr<std::vector<std::string>> SingleHumanCount() {
  CROWDRL_ASSIGN_OR_RETURN(const std::vector<int> counts, HumanCounts());
  if (counts.size() > 1) {
    return absl::InvalidArgumentError("--humans takes one count here");
  }
  if (counts.empty()) return std::vector<std::string>{};
  return std::vector<std::string>{absl::StrCat("env.human_num=", counts[0])};
}

void WriteAgent(JsonWriter& json, const env::AgentState& a) {
  json.BeginObject()
      .Field("px", a.position.x())
      .Field("py", a.position.y())
      .Field("gx", a.goal.x())
      .Field("gy", a.goal.y())
      .Field("vx", a.velocity.x())
      .Field("vy", a.velocity.y())
      .Field("radius", a.radius)
      .Field("v_pref", a.v_pref);
}

void WriteTerms(JsonWriter& json, const env::RewardTerms& t) {
  json.BeginObject().Field("total", t.total());
  const std::array<double, env::kNumRewardTerms> values = t.values();
  for (int i = 0; i < env::kNumRewardTerms; ++i) json.Field(env::kRewardTermNames[i], values[i]);
  json.EndObject();
}

}  // namespace

absl::Status RunSimScenario(const CommandContext& context) {
  CROWDRL_ASSIGN_OR_RETURN(const std::vector<std::string> extra, SingleHumanCount());
  CROWDRL_ASSIGN_OR_RETURN(const v1::RunConfig config, ResolveRunConfig(context, extra));
  env::CrowdEnv env(ToEnvParams(config.env()), ToRewardParams(config.reward()));
  const uint32_t seed = absl::GetFlag(FLAGS_seed);
  env.Reset(seed);
  JsonWriter json;
  json.BeginObject().Field("seed", static_cast<long long>(seed)).Key("robot");
  WriteAgent(json, env.robot());
  json.EndObject().Key("humans").BeginArray();
  for (const env::AgentState& h : env.humans()) {
    WriteAgent(json, h);
    json.EndObject();
  }
  json.EndArray().EndObject();
  return WriteText(absl::GetFlag(FLAGS_out), json.str() + "\n");
}

absl::Status RunSimRollout(const CommandContext& context) {
  CROWDRL_ASSIGN_OR_RETURN(std::vector<std::string> extra, SingleHumanCount());
  if (!absl::GetFlag(FLAGS_robot_policy).empty()) {
    extra.push_back(
        absl::StrCat("eval.robot_policy=", absl::GetFlag(FLAGS_robot_policy)));
  }
  CROWDRL_ASSIGN_OR_RETURN(const v1::RunConfig config, ResolveRunConfig(context, extra));
  CROWDRL_ASSIGN_OR_RETURN(std::unique_ptr<env::RobotPolicy> policy,
                           env::MakeRobotPolicy(EnumSpelling(config.eval().robot_policy())));
  env::EnvParams params = ToEnvParams(config.env());
  params.intrusion_metrics = true;
  env::CrowdEnv env(params, ToRewardParams(config.reward()));
  const uint32_t seed = absl::GetFlag(FLAGS_seed);
  env.Reset(seed);
  policy->Reset(env);

  CROWDRL_ASSIGN_OR_RETURN(std::unique_ptr<OutputFile> out,
                           OutputFile::Open(absl::GetFlag(FLAGS_out)));
  JsonWriter json;
  const int max_steps =
      static_cast<int>(params.time_limit / params.time_step) + 1;
  for (int step = 0; step < max_steps && !env.done(); ++step) {
    // The line describes the pre-move state the step's reward was computed
    // on, the action taken, and the step's reward terms and outcome.
    json.Clear();
    json.BeginObject()
        .Field("step", step)
        .Field("time", env.time())
        .Key("robot");
    WriteAgent(json, env.robot());
    json.EndObject().Key("humans").BeginArray();
    for (size_t i = 0; i < env.humans().size(); ++i) {
      WriteAgent(json, env.humans()[i]);
      json.Field("visible", env.visible()[i] != 0).EndObject();
    }
    json.EndArray();
    const Eigen::Vector2d action = policy->Act(env);
    const env::StepResult r = env.Step(action);
    json.Key("action").BeginArray().Value(action.x()).Value(action.y()).EndArray();
    json.Field("reward", r.reward).Key("terms");
    WriteTerms(json, r.terms);
    json.Field("risk", r.risk)
        .Field("d_min", r.d_min)
        .Field("pred_k", r.pred_k)
        .Field("intrusion", r.intrusion)
        .Field("outcome", env::OutcomeName(r.outcome))
        .Field("done", r.done)
        .EndObject();
    CROWDRL_RETURN_IF_ERROR(out->Write(json.str() + "\n"));
  }
  const env::EpisodeSummary& e = env.episode();
  std::fprintf(stderr,
               "crowdrl sim rollout: seed %u, %s after %d steps, return %.3f\n",
               seed, env::OutcomeName(e.outcome), e.steps, e.episode_return);
  return out->Close();
}

absl::Status RunSimOrca(const CommandContext& context) {
  CROWDRL_ASSIGN_OR_RETURN(const v1::RunConfig config, ResolveRunConfig(context, {}));
  const std::string input = absl::GetFlag(FLAGS_input);
  if (input.empty()) return absl::InvalidArgumentError("--input is required");
  CROWDRL_ASSIGN_OR_RETURN(
      const CsvTable table,
      ReadNumericCsvFile(input, {"case", "neighbor_dist", "px", "py", "vx", "vy",
                                 "radius", "v_pref", "gx", "gy"}));
  const env::EnvParams params = ToEnvParams(config.env());
  // Group rows by case; agents of a case see each other.
  std::vector<long long> case_ids;
  std::vector<std::vector<int>> members;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const std::vector<double>& row = table.rows[r];
    if (row[1] <= 0 || row[6] <= 0 || row[7] <= 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          input, ":", table.line_numbers[r],
          ": neighbor_dist, radius and v_pref must be > 0"));
    }
    const long long id = static_cast<long long>(row[0]);
    size_t g = 0;
    while (g < case_ids.size() && case_ids[g] != id) ++g;
    if (g == case_ids.size()) {
      case_ids.push_back(id);
      members.emplace_back();
    }
    members[g].push_back(static_cast<int>(r));
  }
  std::vector<Eigen::Vector2d> velocity(table.rows.size());
  for (const std::vector<int>& group : members) {
    std::vector<env::OrcaAgentSpec> agents;
    for (int r : group) {
      const std::vector<double>& row = table.rows[r];
      env::OrcaAgentSpec a;
      a.neighbor_dist = row[1];
      a.position = {row[2], row[3]};
      a.velocity = {row[4], row[5]};
      a.radius = row[6];
      a.v_pref = row[7];
      a.goal = {row[8], row[9]};
      agents.push_back(a);
    }
    const std::vector<Eigen::Vector2d> v =
        env::EgoOrcaVelocities(agents, params.humans, params.time_step);
    for (size_t k = 0; k < group.size(); ++k) velocity[group[k]] = v[k];
  }
  std::string text = "case,vx,vy\n";
  for (size_t r = 0; r < table.rows.size(); ++r) {
    absl::StrAppendFormat(&text, "%d,%.9g,%.9g\n",
                          static_cast<long long>(table.rows[r][0]),
                          velocity[r].x(), velocity[r].y());
  }
  return WriteText(absl::GetFlag(FLAGS_out), text);
}

absl::Status RunConfigCommand(const CommandContext& context) {
  CROWDRL_ASSIGN_OR_RETURN(const v1::RunConfig config, ResolveRunConfig(context, {}));
  if (!absl::GetFlag(FLAGS_describe_policy)) {
    return WriteText(absl::GetFlag(FLAGS_out), ConfigToText(config));
  }
  CROWDRL_ASSIGN_OR_RETURN(policy::ActorCritic net, policy::MakeNetwork(config));
  const policy::NetworkDims& d = net->dims();
  const int slots = config.env().human_num();
  std::string text = absl::StrFormat(
      "policy.kind: %s\n"
      "input: robot 9, %d human slots x %d (env.predictor %s) + mask\n"
      "robot embedding R: %d\nhuman embedding E: %d\n"
      "human-human self-attention A: %s\nhuman feature F: %d\n"
      "robot-human attention key K: %d\nnode embedding N: %d\nGRU hidden G: %d\n"
      "output O: %d\nparameters: %d\n",
      EnumSpelling(d.kind), slots, d.slot_size, EnumSpelling(config.env().predictor()),
      d.robot_embed, d.human_embed,
      d.attn_size > 0 ? absl::StrFormat("%d, %d heads", d.attn_size, d.attn_heads)
                      : std::string("none"),
      d.human_feature, d.rh_key, d.node_embed, d.gru_hidden, d.output, net->ParameterCount());
  return WriteText(absl::GetFlag(FLAGS_out), text);
}

}  // namespace crowdrl::cli
