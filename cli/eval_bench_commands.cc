// crowdrl eval (scripted robot policies) and crowdrl bench env.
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
#include "cli/commands.h"
#include "cli/flags.h"
#include "cli/output.h"
#include "common/config.h"
#include "common/json_writer.h"
#include "common/status_macros.h"
#include "env/crowd_env.h"
#include "env/evaluate.h"
#include "env/robot_policy.h"
#include "env/seeds.h"
#include "experiments/results.h"
#include "learner/checkpoint.h"
#include "learner/local_trainer.h"
#include "learner/op_profile.h"
#include "policy/learned_robot_policy.h"
#include "policy/policy.h"

namespace crowdrl::cli {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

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
  if (!checkpoint.empty()) {
    CROWDRL_ASSIGN_OR_RETURN(const experiments::ResolvedCheckpoint resolved,
                             experiments::ResolveCheckpoint(checkpoint));
    checkpoint = resolved.path;
    checkpoint_kind = resolved.which;
    std::fprintf(stderr, "crowdrl eval: checkpoint %s (%s)\n", checkpoint.c_str(),
                 resolved.Describe().c_str());
  }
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
    CROWDRL_ASSIGN_OR_RETURN(config, LoadConfig(context, extra));
  } else {
    CROWDRL_ASSIGN_OR_RETURN(learner::CheckpointContents loaded,
                             learner::LoadCheckpoint(checkpoint));
    std::vector<std::string> overrides = context.overrides;
    overrides.insert(overrides.end(), extra.begin(), extra.end());
    CROWDRL_ASSIGN_OR_RETURN(config, OverrideRunConfig(loaded.config, overrides));
    if (policy::SlotSizeFor(config.env()) != loaded.net->dims().slot_size) {
      return absl::InvalidArgumentError(absl::StrCat(
          "env.predictor / env.predict_steps give ", policy::SlotSizeFor(config.env()),
          " numbers per human slot, but the checkpoint's network reads ",
          loaded.net->dims().slot_size));
    }
    learned_net = loaded.net;
  }
  CROWDRL_ASSIGN_OR_RETURN(std::vector<int> counts, HumanCounts());
  if (counts.empty()) counts.push_back(config.env().human_num());
  const v1::EvalConfig& ev = config.eval();
  CROWDRL_ASSIGN_OR_RETURN(const std::vector<uint32_t> seeds,
                           env::EvaluationSeeds(ev.protocol(), ev.cases(), FirstEvalSeed(ev)));
  CROWDRL_RETURN_IF_ERROR(env::MakeRobotPolicy(ev.robot_policy()).status());
  const int threads = ev.threads() > 0
                          ? ev.threads()
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const std::string policy_name =
      checkpoint.empty() ? ev.robot_policy() : absl::StrCat("checkpoint:", checkpoint);
  env::RobotPolicyFactory factory;
  if (checkpoint.empty()) {
    factory = [&policy_name]() {
      return std::move(env::MakeRobotPolicy(policy_name)).value();
    };
  } else {
    // All workers share the network: LearnedRobotPolicy serialises inference
    // (docs/policy.md, "Threads"). Runs in each worker thread, where OpenMP's
    // thread count is set per thread.
    factory = [net = learned_net]() -> std::unique_ptr<env::RobotPolicy> {
      torch::set_num_threads(1);
      return std::make_unique<policy::LearnedRobotPolicy>(net);
    };
  }

  std::vector<env::EvalMetrics> results;
  std::vector<double> wall;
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
      if (done == total || Seconds(last_print) > 2.0) {
        last_print = Clock::now();
        std::fprintf(stderr, "crowdrl eval: %d humans: %d/%d episodes\n", humans,
                     done, total);
      }
    };
    const Clock::time_point start = Clock::now();
    const std::vector<env::EpisodeSummary> episodes =
        env::RunEpisodes(ToEnvParams(cell.env()), ToRewardParams(cell.reward()),
                         seeds, factory, options);
    wall.push_back(Seconds(start));
    results.push_back(env::SummarizeEpisodes(episodes));
  }

  const double arena = config.env().arena_size();
  std::string table = absl::StrFormat(
      "robot_policy=%s protocol=%s cases=%d first_seed=%u reward=%s predictor=%s\n\n"
      "| humans | density (1/m^2) | SR | collision | timeout | NT (s) | PL (m) "
      "| ITR (%%) | SD (m) |\n|---|---|---|---|---|---|---|---|---|\n",
      policy_name, ev.protocol(), ev.cases(), FirstEvalSeed(ev), config.reward().kind(),
      config.env().predictor());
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
  JsonWriter json;
  json.BeginObject()
      .Field("robot_policy", policy_name)
      .Field("protocol", ev.protocol())
      .Field("cases", ev.cases())
      .Key("first_seed").Int(FirstEvalSeed(ev))
      .Field("checkpoint_kind", checkpoint_kind)
      .Field("reward_kind", config.reward().kind())
      .Field("predictor", config.env().predictor())
      .Field("threads", threads)
      .Key("results")
      .BeginArray();
  for (size_t i = 0; i < counts.size(); ++i) {
    const env::EvalMetrics& m = results[i];
    json.BeginObject()
        .Field("humans", counts[i])
        .Field("density_per_m2", Density(counts[i], arena))
        .Field("episodes", m.episodes)
        .Field("success_rate", m.success_rate)
        .Field("collision_rate", m.collision_rate)
        .Field("timeout_rate", m.timeout_rate)
        .Field("navigation_time_s", m.nav_time)
        .Field("path_length_m", m.path_length)
        .Field("intrusion_time_ratio", m.intrusion_ratio)
        .Field("social_distance_m", m.social_distance)
        .Field("mean_return", m.mean_return)
        .Field("wall_time_s", wall[i])
        .EndObject();
  }
  json.EndArray().EndObject();
  return WriteText(out_path, json.str() + "\n");
}

absl::Status RunBenchEnv(const CommandContext& context) {
  std::vector<std::string> extra;
  if (!absl::GetFlag(FLAGS_predictor).empty()) {
    extra.push_back(absl::StrCat("env.predictor=", absl::GetFlag(FLAGS_predictor)));
  }
  CROWDRL_ASSIGN_OR_RETURN(const v1::RunConfig config, LoadConfig(context, extra));
  CROWDRL_ASSIGN_OR_RETURN(std::vector<int> counts, HumanCounts());
  if (counts.empty()) counts = {10, 20, 30};
  const double seconds = absl::GetFlag(FLAGS_seconds);
  if (!(seconds > 0 && seconds <= 600)) {
    return absl::InvalidArgumentError(
        absl::StrCat("--seconds must be in (0, 600], got ", seconds));
  }
  std::printf("predictor=%s reward=%s, one thread, goal-seeking robot, auto-reset\n\n"
              "| humans | steps | seconds | steps/s | episodes |\n|---|---|---|---|---|\n",
              config.env().predictor().c_str(), config.reward().kind().c_str());
  for (int humans : counts) {
    v1::RunConfig cell = config;
    cell.mutable_env()->set_human_num(humans);
    CROWDRL_RETURN_IF_ERROR(ValidateRunConfig(cell));
    env::CrowdEnv env(ToEnvParams(cell.env()), ToRewardParams(cell.reward()));
    env::GoalPolicy policy;
    int64_t episodes = 0, steps = 0;
    env.Reset(env::TrainingSeed(0, 1, episodes));
    const Clock::time_point start = Clock::now();
    double elapsed = 0.0;
    // Check the clock every 256 steps; the loop ends after `seconds`.
    while (elapsed < seconds) {
      for (int i = 0; i < 256; ++i) {
        if (env.done()) env.Reset(env::TrainingSeed(0, 1, ++episodes));
        env.Step(policy.Act(env));
        ++steps;
      }
      elapsed = Seconds(start);
    }
    std::printf("| %d | %lld | %.2f | %.0f | %lld |\n", humans,
                static_cast<long long>(steps), elapsed, steps / elapsed,
                static_cast<long long>(episodes + 1));
    std::fflush(stdout);
  }
  return absl::OkStatus();
}

}  // namespace crowdrl::cli

namespace crowdrl::cli {
namespace {

// One profiled update: the ppo.* / net.* scopes (inclusive time), then the
// ops by self time with their share, and the FLOP rate of the matrix products
// beside a plain GEMM on this core.
void PrintProfile(const std::string& kind, const learner::OpProfile& p) {
  double flops = 0.0, flop_us = 0.0, self_total = 0.0;
  for (const learner::OpTime& op : p.ops) {
    if (!absl::StartsWith(op.name, "ppo.") && !absl::StartsWith(op.name, "net.")) {
      self_total += op.self_us;
    }
    if (op.flops > 0) {
      flops += op.flops;
      flop_us += op.self_us;
    }
  }
  std::printf("\n### `%s`: one update under the profiler (%.1f ms wall with profiling, "
              "%lld ops)\n\n| scope | calls | ms (inclusive) | share of wall |\n|---|---|---|---|\n",
              kind.c_str(), p.wall_us / 1e3, static_cast<long long>(p.events));
  for (const learner::OpTime& op : p.ops) {
    if (absl::StartsWith(op.name, "ppo.") || absl::StartsWith(op.name, "net.")) {
      std::printf("| %s | %lld | %.1f | %.0f%% |\n", op.name.c_str(),
                  static_cast<long long>(op.calls), op.total_us / 1e3,
                  100.0 * op.total_us / p.wall_us);
    }
  }
  std::printf("\n| op (self time) | calls | ms | share | us per call | GFLOP/s |\n"
              "|---|---|---|---|---|---|\n");
  int shown = 0;
  for (const learner::OpTime& op : p.ops) {
    if (absl::StartsWith(op.name, "ppo.") || absl::StartsWith(op.name, "net.")) continue;
    if (++shown > 25) break;
    std::printf("| %s | %lld | %.1f | %.1f%% | %.1f | %s |\n", op.name.c_str(),
                static_cast<long long>(op.calls), op.self_us / 1e3,
                100.0 * op.self_us / std::max(1.0, self_total),
                op.self_us / static_cast<double>(op.calls),
                op.flops > 0 ? absl::StrFormat("%.2f", op.flops / op.self_us / 1e3).c_str()
                             : "");
  }
  std::printf("\nmatrix products: %.1f MFLOP in %.1f ms of self time (%.2f GFLOP/s); "
              "everything else: %.1f ms\n",
              flops / 1e6, flop_us / 1e3, flop_us > 0 ? flops / flop_us / 1e3 : 0.0,
              (self_total - flop_us) / 1e3);
  std::printf("plain sgemm on this thread: 240x64x64 %.2f, 240x128x384 %.2f, 8x128x384 %.2f, "
              "2400x512x512 %.2f GFLOP/s\n",
              learner::GemmFlops(240, 64, 64) / 1e9, learner::GemmFlops(240, 128, 384) / 1e9,
              learner::GemmFlops(8, 128, 384) / 1e9, learner::GemmFlops(2400, 512, 512) / 1e9);
}

}  // namespace

absl::Status RunBenchLearner(const CommandContext& context) {
  const double seconds = absl::GetFlag(FLAGS_seconds);
  if (!(seconds > 0 && seconds <= 600)) {
    return absl::InvalidArgumentError(
        absl::StrCat("--seconds must be in (0, 600], got ", seconds));
  }
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::printf(
      "PPO update = ppo.num_envs x ppo.num_steps samples, ppo.epochs x "
      "ppo.minibatches gradient steps, at 1 and %d update threads (ppo.update_threads); "
      "LibTorch intra-op threads: %d\n\n"
      "| policy | parameters | batch (envs x steps) | update threads | update (s) | speed-up | "
      "PPO samples/s | inference actions/s (batch of envs) |\n|---|---|---|---|---|---|---|---|\n",
      cores, torch::get_num_threads());
  std::vector<std::pair<std::string, learner::OpProfile>> profiles;
  for (const std::string& kind : absl::GetFlag(FLAGS_policies)) {
    double one_thread_s = 0.0;
    for (int threads : cores > 1 ? std::vector<int>{1, cores} : std::vector<int>{1}) {
      CROWDRL_ASSIGN_OR_RETURN(
          const v1::RunConfig config,
          LoadConfig(context, {absl::StrCat("policy.kind=", kind),
                               absl::StrCat("ppo.update_threads=", threads)}));
      CROWDRL_ASSIGN_OR_RETURN(std::unique_ptr<learner::LocalTrainer> trainer,
                               learner::LocalTrainer::Create(config));
      trainer->Iterate();  // warm-up: allocator, first-touch, Adam state
      const learner::RolloutBatch batch = trainer->Collect();
      // PPO updates on the same batch until the time is used (at least two).
      int updates = 0;
      double update_total = 0.0;
      while (updates < 2 || update_total < seconds) {
        update_total += trainer->ppo().Update(batch).update_seconds;
        ++updates;
      }
      const double update_s = update_total / updates;
      if (threads == 1) one_thread_s = update_s;
      // Inference: one step for all envs, as an actor does.
      policy::ActorCritic& net = trainer->ppo().net();
      const torch::Tensor obs = batch.obs[0];
      const torch::Tensor hidden = batch.hidden0;
      const torch::Tensor starts = torch::zeros({batch.envs()});
      int calls = 0;
      const Clock::time_point start = Clock::now();
      while (calls < 10 || Seconds(start) < seconds / 2) {
        policy::Act(net, obs, hidden, starts, false, &trainer->ppo().generator());
        ++calls;
      }
      const double act_s = Seconds(start);
      std::printf("| %s | %lld | %lld x %lld | %d | %.4f | %.2f | %.0f | %.0f (%lld) |\n",
                  kind.c_str(), static_cast<long long>(net->ParameterCount()),
                  static_cast<long long>(batch.envs()), static_cast<long long>(batch.steps()),
                  threads, update_s, one_thread_s / update_s,
                  batch.envs() * batch.steps() / update_s, calls * batch.envs() / act_s,
                  static_cast<long long>(batch.envs()));
      std::fflush(stdout);
      if (absl::GetFlag(FLAGS_profile) && threads == 1) {
        profiles.push_back({kind, learner::ProfileOps([&] { trainer->ppo().Update(batch); })});
      }
    }
  }
  for (const auto& [kind, profile] : profiles) PrintProfile(kind, profile);
  return absl::OkStatus();
}

}  // namespace crowdrl::cli
