// crowdrl eval: success, collision and timeout rates, times, path lengths,
// intrusion and social distance of a scripted robot or a checkpoint on the
// test (or any seeded) cases, at one or several crowd sizes.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/status/status.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "cli/checkpoint_config.h"
#include "cli/commands.h"
#include "cli/flags.h"
#include "cli/output.h"
#include "common/proto_json.h"
#include "common/status_macros.h"
#include "common/stopwatch.h"
#include "config/config.h"
#include "config/enum_spelling.h"
#include "config/env_params.h"
#include "env/evaluate.h"
#include "env/robot_policy.h"
#include "env/seeds.h"
#include "experiments/results.h"
#include "policy/learned_robot_policy.h"
#include "policy/policy.h"

namespace crowdrl::cli {
namespace {

using Clock = SteadyClock;

// Humans per m^2 of the 12 m x 12 m arena (the paper's density).
double Density(int humans, double arena_size) {
  return humans / (2.0 * arena_size * 2.0 * arena_size);
}

std::string Cell(double v, const char* format) {
  return std::isfinite(v) ? absl::StrFormat(format, v) : std::string("-");
}

}  // namespace

absl::Status RunEval(const CommandContext& context) {
  std::string checkpoint = absl::GetFlag(FLAGS_checkpoint);
  std::string checkpoint_kind;
  std::vector<std::string> extra;
  if (!checkpoint.empty() && !absl::GetFlag(FLAGS_robot_policy).empty()) {
    return absl::InvalidArgumentError("--checkpoint and --robot_policy are exclusive");
  }
  if (!checkpoint.empty() && !absl::GetFlag(FLAGS_config).empty()) {
    return absl::InvalidArgumentError(
        "--checkpoint brings its own config; change it with --set, not --config");
  }
  if (!absl::GetFlag(FLAGS_robot_policy).empty()) {
    extra.push_back(
        absl::StrCat("eval.robot_policy=", absl::GetFlag(FLAGS_robot_policy)));
  }
  if (absl::GetFlag(FLAGS_cases) != 0) {
    extra.push_back(absl::StrCat("eval.cases=", absl::GetFlag(FLAGS_cases)));
  }
  if (!absl::GetFlag(FLAGS_protocol).empty()) {
    extra.push_back(absl::StrCat("eval.protocol=", absl::GetFlag(FLAGS_protocol)));
  }
  if (absl::GetFlag(FLAGS_first_seed) >= 0) {
    extra.push_back(absl::StrCat("eval.first_seed=", absl::GetFlag(FLAGS_first_seed)));
  }
  if (absl::GetFlag(FLAGS_threads) >= 0) {
    extra.push_back(absl::StrCat("eval.threads=", absl::GetFlag(FLAGS_threads)));
  }
  v1::RunConfig config;
  policy::ActorCritic learned_net{nullptr};  // set with --checkpoint
  if (checkpoint.empty()) {
    CROWDRL_ASSIGN_OR_RETURN(config, ResolveRunConfig(context, extra));
  } else {
    CROWDRL_ASSIGN_OR_RETURN(const CommandCheckpoint loaded,
                             LoadCommandCheckpoint(context, checkpoint, extra));
    checkpoint = loaded.resolved.path;
    checkpoint_kind = loaded.resolved.which;
    std::fprintf(stderr, "crowdrl eval: checkpoint %s (%s)\n", checkpoint.c_str(),
                 loaded.resolved.Describe().c_str());
    config = loaded.contents.config;
    learned_net = loaded.contents.net;
  }
  CROWDRL_ASSIGN_OR_RETURN(std::vector<int> counts, HumanCounts());
  if (counts.empty()) counts.push_back(config.env().human_num());
  const v1::EvalConfig& ev = config.eval();
  CROWDRL_ASSIGN_OR_RETURN(
      const std::vector<uint32_t> seeds,
      env::EvaluationSeeds(EnumSpelling(ev.protocol()), ev.cases(), FirstEvalSeed(ev)));
  CROWDRL_RETURN_IF_ERROR(env::MakeRobotPolicy(EnumSpelling(ev.robot_policy())).status());
  const int threads = ev.threads() > 0
                          ? ev.threads()
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const std::string policy_name = checkpoint.empty() ? EnumSpelling(ev.robot_policy())
                                                     : absl::StrCat("checkpoint:", checkpoint);
  env::RobotPolicyFactory factory;
  if (checkpoint.empty()) {
    factory = [&policy_name]() {
      return std::move(env::MakeRobotPolicy(policy_name)).value();
    };
  } else {
    // All workers share the network and run inference at the same time
    // (docs/policy.md, "Threads"). Runs in each worker thread, where OpenMP's
    // thread count is set per thread.
    factory = [net = learned_net]() -> std::unique_ptr<env::RobotPolicy> {
      torch::set_num_threads(1);
      return std::make_unique<policy::LearnedRobotPolicy>(net);
    };
  }

  std::vector<env::EvalMetrics> results;
  std::vector<double> wall;
  std::string episode_rows = absl::StrCat(experiments::kEpisodesCsvHeader, "\n");
  for (int humans : counts) {
    v1::RunConfig cell = config;
    cell.mutable_env()->set_human_num(humans);
    CROWDRL_RETURN_IF_ERROR(ValidateRunConfig(cell));
    env::EvalOptions options;
    options.threads = threads;
    std::mutex mu;
    Clock::time_point last_print = Clock::now();
    options.progress = [&](int done, int total) {
      std::lock_guard<std::mutex> lock(mu);
      if (done == total || SecondsSince(last_print) > 2.0) {
        last_print = Clock::now();
        std::fprintf(stderr, "crowdrl eval: %d humans: %d/%d episodes\n", humans,
                     done, total);
      }
    };
    const Clock::time_point start = Clock::now();
    const std::vector<env::EpisodeSummary> episodes =
        env::RunEpisodes(ToEnvParams(cell.env()), ToRewardParams(cell.reward()),
                         seeds, factory, options);
    wall.push_back(SecondsSince(start));
    results.push_back(env::SummarizeEpisodes(episodes));
    absl::StrAppend(&episode_rows, experiments::EpisodesCsvRows(humans, episodes));
  }
  if (const std::string path = absl::GetFlag(FLAGS_episodes_out); !path.empty()) {
    CROWDRL_RETURN_IF_ERROR(WriteText(path, episode_rows));
  }

  const double arena = config.env().arena_size();
  std::string table = absl::StrFormat(
      "robot_policy=%s protocol=%s cases=%d first_seed=%u reward=%s predictor=%s\n\n"
      "| humans | density (1/m^2) | SR | collision | timeout | NT (s) | PL (m) "
      "| ITR (%%) | SD (m) |\n|---|---|---|---|---|---|---|---|---|\n",
      policy_name, EnumSpelling(ev.protocol()), ev.cases(), FirstEvalSeed(ev),
      EnumSpelling(config.reward().kind()), EnumSpelling(config.env().predictor()));
  for (size_t i = 0; i < counts.size(); ++i) {
    const env::EvalMetrics& m = results[i];
    absl::StrAppendFormat(&table, "| %d | %.3f | %.3f | %.3f | %.3f | %s | %s | %s | %s |\n",
                          counts[i], Density(counts[i], arena), m.success_rate,
                          m.collision_rate, m.timeout_rate,
                          Cell(m.nav_time, "%.2f"), Cell(m.path_length, "%.2f"),
                          Cell(100.0 * m.intrusion_ratio, "%.2f"),
                          Cell(m.social_distance, "%.3f"));
  }
  std::fputs(table.c_str(), stdout);

  const std::string out_path = absl::GetFlag(FLAGS_out);
  if (out_path.empty()) return absl::OkStatus();
  v1::EvalResult file;
  file.set_robot_policy(policy_name);
  file.set_protocol(EnumSpelling(ev.protocol()));
  file.set_cases(ev.cases());
  file.set_first_seed(FirstEvalSeed(ev));
  file.set_checkpoint_kind(checkpoint_kind);
  file.set_reward_kind(EnumSpelling(config.reward().kind()));
  file.set_predictor(EnumSpelling(config.env().predictor()));
  file.set_threads(threads);
  for (size_t i = 0; i < counts.size(); ++i) {
    const env::EvalMetrics& m = results[i];
    v1::EvalRow& row = *file.add_results();
    row.set_humans(counts[i]);
    row.set_density_per_m2(Density(counts[i], arena));
    row.set_episodes(m.episodes);
    experiments::SetEvalMetrics(m, &row);
    row.set_wall_time_s(wall[i]);
  }
  return WriteText(out_path, ProtoToJson(file));
}

}  // namespace crowdrl::cli
