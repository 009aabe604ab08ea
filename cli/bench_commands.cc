// crowdrl bench env / learner / train: the simulator's step rate, the PPO
// update's time (at 1 and N threads, with an op profile), and the whole
// actor-learner pipeline's env steps per second.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "absl/flags/flag.h"
#include "absl/status/status.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "cli/checkpoint_config.h"
#include "cli/commands.h"
#include "cli/flags.h"
#include "cli/local_run.h"
#include "cli/output.h"
#include "common/json_writer.h"
#include "common/signals.h"
#include "common/status_macros.h"
#include "common/stopwatch.h"
#include "config/config.h"
#include "config/enum_spelling.h"
#include "config/env_params.h"
#include "env/crowd_env.h"
#include "env/env_batch.h"
#include "env/robot_policy.h"
#include "env/seeds.h"
#include "experiments/results.h"
#include "learner/learner.h"
#include "learner/local_trainer.h"
#include "learner/op_profile.h"
#include "policy/matmul.h"
#include "policy/policy.h"
#include "policy/rollout.h"
#include "predictor/gst_inference.h"
#include "predictor/gst_predictor.h"
#include "predictor/trajectories.h"

namespace crowdrl::cli {

using Clock = SteadyClock;

absl::Status RunBenchEnv(const CommandContext& context) {
  std::vector<std::string> extra;
  if (!absl::GetFlag(FLAGS_predictor).empty()) {
    extra.push_back(absl::StrCat("env.predictor=", absl::GetFlag(FLAGS_predictor)));
  }
  // With --checkpoint: its network drives the robot through the actor's own
  // rollout loop (batched inference, sampled actions), in its stored config.
  const std::string checkpoint = absl::GetFlag(FLAGS_checkpoint);
  policy::ActorCritic net{nullptr};
  v1::RunConfig config;
  if (checkpoint.empty()) {
    CROWDRL_ASSIGN_OR_RETURN(config, ResolveRunConfig(context, extra));
  } else {
    CROWDRL_ASSIGN_OR_RETURN(CommandCheckpoint loaded,
                             LoadCommandCheckpoint(context, checkpoint, extra));
    config = loaded.contents.config;
    net = loaded.contents.net;
    net->eval();
    torch::set_num_threads(1);  // as an actor process runs it
  }
  CROWDRL_ASSIGN_OR_RETURN(std::vector<int> counts, HumanCounts());
  if (counts.empty()) counts = {10, 20, 30};
  const double seconds = absl::GetFlag(FLAGS_seconds);
  if (!(seconds > 0 && seconds <= 600)) {
    return absl::InvalidArgumentError(
        absl::StrCat("--seconds must be in (0, 600], got ", seconds));
  }
  const int num_envs = std::max(1, absl::GetFlag(FLAGS_envs));
  if (num_envs > env::kMaxEnvsPerActor) {
    return absl::InvalidArgumentError(
        absl::StrCat("--envs must be at most ", env::kMaxEnvsPerActor, ", got ", num_envs));
  }
  if (net) {
    std::printf(
        "predictor=%s reward=%s, one thread, %d env(s) in one batch, the policy of %s "
        "(policy.kind %s) through the actor's rollout loop, auto-reset\n\n"
        "| humans | steps | seconds | steps/s | episodes finished | in env (incl. predictor) | "
        "in network |\n|---|---|---|---|---|---|---|\n",
        EnumSpelling(config.env().predictor()).c_str(),
        EnumSpelling(config.reward().kind()).c_str(), num_envs, checkpoint.c_str(),
        EnumSpelling(config.policy().kind()).c_str());
  } else {
    std::printf(
        "predictor=%s reward=%s, one thread, %d env(s) in one batch, goal-seeking "
        "robot, auto-reset\n\n"
        "| humans | steps | seconds | steps/s | episodes finished |\n|---|---|---|---|---|\n",
        EnumSpelling(config.env().predictor()).c_str(),
        EnumSpelling(config.reward().kind()).c_str(), num_envs);
  }
  for (int humans : counts) {
    v1::RunConfig cell = config;
    cell.mutable_env()->set_human_num(humans);
    CROWDRL_RETURN_IF_ERROR(ValidateRunConfig(cell));
    // K envs stepped as one EnvBatch, as an actor does (with gst: one
    // batched prediction per step for all K).
    env::EnvBatch envs(num_envs, ToEnvParams(cell.env()), ToRewardParams(cell.reward()));
    int64_t episodes = 0, steps = 0;  // episodes: finished ones
    double env_seconds = 0.0, network_seconds = 0.0;
    envs.Reset();
    const Clock::time_point start = Clock::now();
    double elapsed = 0.0;
    if (net) {
      policy::RolloutCollector collector(&envs, net->dims().gru_hidden,
                                         policy::SamplingSeed(cell.seed(), 0));
      // Chunks of ppo.num_steps steps, as the actor collects them.
      const int64_t chunk = cell.ppo().num_steps();
      while (elapsed < seconds) {
        policy::RolloutInfo info;
        (void)collector.Collect(net, chunk, &info);
        steps += chunk * num_envs;
        episodes += static_cast<int64_t>(info.finished.size());
        env_seconds += info.env_seconds;
        network_seconds += info.inference_seconds;
        elapsed = SecondsSince(start);
      }
      std::printf("| %d | %lld | %.2f | %.0f | %lld | %.0f%% | %.0f%% |\n", humans,
                  static_cast<long long>(steps), elapsed, steps / elapsed,
                  static_cast<long long>(episodes), 100.0 * env_seconds / elapsed,
                  100.0 * network_seconds / elapsed);
      std::fflush(stdout);
      continue;
    }
    env::GoalPolicy policy;
    std::vector<double> actions(2 * num_envs);
    // Check the clock every 256 env steps; the loop ends after `seconds`.
    while (elapsed < seconds) {
      for (int i = 0; i < 256; i += num_envs) {
        for (int e = 0; e < num_envs; ++e) {
          const Eigen::Vector2d a = policy.Act(envs.env(e));
          actions[2 * e] = a.x();
          actions[2 * e + 1] = a.y();
        }
        envs.Step(actions.data());
        steps += num_envs;
      }
      episodes += static_cast<int64_t>(envs.TakeFinished().size());
      elapsed = SecondsSince(start);
    }
    std::printf("| %d | %lld | %.2f | %.0f | %lld |\n", humans, static_cast<long long>(steps),
                elapsed, steps / elapsed, static_cast<long long>(episodes));
    std::fflush(stdout);
  }
  return absl::OkStatus();
}

namespace {

// One profiled update: the ppo.* / net.* scopes (inclusive time), then the
// ops by self time with their share, and the FLOP rate of the matrix products
// beside a plain GEMM on this core.
// `peak`: the peak probe's GFLOP/s for the kernel in use (0: none).
void PrintProfile(const std::string& kind, const learner::OpProfile& p, double peak = 0.0) {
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
  const double rate = flop_us > 0 ? flops / flop_us / 1e3 : 0.0;
  std::printf("\nmatrix products: %.1f MFLOP in %.1f ms of self time (%.2f GFLOP/s%s); "
              "everything else: %.1f ms\n",
              flops / 1e6, flop_us / 1e3, rate,
              peak > 0 ? absl::StrFormat(", %.0f%% of the peak probe", 100.0 * rate / peak).c_str()
                       : "",
              (self_total - flop_us) / 1e3);
  std::printf("plain sgemm on this thread: 240x64x64 %.2f, 240x128x384 %.2f, 8x128x384 %.2f, "
              "2400x512x512 %.2f GFLOP/s\n",
              learner::GemmFlops(240, 64, 64) / 1e9, learner::GemmFlops(240, 128, 384) / 1e9,
              learner::GemmFlops(8, 128, 384) / 1e9, learner::GemmFlops(2400, 512, 512) / 1e9);
}

// The peak probe: GFLOP/s of one large product (2400x512x512, the size of
// crowdnav's biggest training products) on this thread, through each kernel
// this machine offers. {oneDNN f32, oneDNN bf16 (0 without AVX512_BF16),
// OpenBLAS}. Leaves the backend as it found it.
struct PeakProbe {
  double onednn_f32 = 0, onednn_bf16 = 0, openblas = 0;
};
PeakProbe ProbePeak() {
  const policy::MatmulBackend active = policy::ActiveMatmulBackend();
  PeakProbe p;
  policy::SetMatmulBackend(policy::MatmulBackend::kOpenBlas);
  p.openblas = learner::GemmFlops(2400, 512, 512) / 1e9;
  policy::SetMatmulBackend(policy::MatmulBackend::kOneDnn);
  p.onednn_f32 = learner::GemmFlops(2400, 512, 512) / 1e9;
  if (policy::OneDnnHasBf16()) {
    const policy::ScopedBf16Products bf16;
    p.onednn_bf16 = learner::GemmFlops(2400, 512, 512) / 1e9;
  }
  policy::SetMatmulBackend(active);
  return p;
}

}  // namespace

absl::Status RunBenchPredictor(const CommandContext& context) {
  const std::string model_path = absl::GetFlag(FLAGS_model);
  if (model_path.empty()) return absl::InvalidArgumentError("--model: a predictor model file");
  const double seconds = absl::GetFlag(FLAGS_seconds);
  if (!(seconds > 0 && seconds <= 600)) {
    return absl::InvalidArgumentError(
        absl::StrCat("--seconds must be in (0, 600], got ", seconds));
  }
  CROWDRL_ASSIGN_OR_RETURN(auto loaded, predictor::LoadGstModel(model_path));
  predictor::GstNet& net = loaded.first;
  const predictor::GstDims dims = loaded.second.dims;
  CROWDRL_ASSIGN_OR_RETURN(std::vector<int> counts, HumanCounts());
  std::vector<std::string> extra = {"env.predictor=const_vel"};
  if (!counts.empty()) extra.push_back(absl::StrCat("env.human_num=", counts[0]));
  CROWDRL_ASSIGN_OR_RETURN(const v1::RunConfig config, ResolveRunConfig(context, extra));
  // Realistic inputs: windows of a few recorded episodes (ORCA robot).
  predictor::CollectOptions collect;
  collect.env = ToEnvParams(config.env());
  collect.episodes = 10;
  collect.first_seed = 4000000;
  CROWDRL_ASSIGN_OR_RETURN(const predictor::TrajectoryData data,
                           predictor::CollectTrajectories(collect));
  const std::vector<int64_t> frames = predictor::WindowFrames(data, 0, data.episodes());
  if (frames.empty()) return absl::InvalidArgumentError("no windows: too few humans seen");
  std::printf("GST inference (arg-max edges, means) on windows of %d humans, %d frames, "
              "horizon %d, one thread (LibTorch intra-op threads: %d): the module's forward "
              "op by op, and GstInference (what env.predictor gst runs)\n\n"
              "| batch (envs) | humans seen (widest) | LibTorch ops: ms per call | "
              "GstInference: ms per call | speed-up | predictions/s |\n"
              "|---|---|---|---|---|---|\n",
              data.humans, dims.history, dims.horizon, torch::get_num_threads());
  const predictor::GstInference fused(*net);
  std::vector<predictor::Windows> profiled;
  for (const int batch : {1, 8, 16}) {
    // Consecutive frames of one recording stand for the envs of one actor.
    std::vector<std::vector<int64_t>> batches;
    for (size_t at = 0; at + batch <= frames.size() && batches.size() < 64; at += batch) {
      batches.emplace_back(frames.begin() + at, frames.begin() + at + batch);
    }
    std::vector<predictor::Windows> windows;
    std::vector<std::vector<float>> positions;
    std::vector<std::vector<uint8_t>> valid;
    double width = 0.0;
    for (const auto& b : batches) {
      windows.push_back(predictor::MakeWindows(data, b, dims.history, dims.horizon));
      const predictor::Windows& w = windows.back();
      width += w.valid.size(2);
      const torch::Tensor p = w.positions.contiguous();
      positions.emplace_back(p.data_ptr<float>(), p.data_ptr<float>() + p.numel());
      const torch::Tensor v = (w.valid > 0.5).to(torch::kUInt8).contiguous();
      valid.emplace_back(v.data_ptr<uint8_t>(), v.data_ptr<uint8_t>() + v.numel());
    }
    c10::InferenceMode inference;
    // Seconds per call of `call(i)`, i cycling over the windows.
    const auto time_calls = [&](const std::function<void(size_t)>& call) {
      int64_t calls = 0;
      const Clock::time_point start = Clock::now();
      double elapsed = 0.0;
      while (elapsed < seconds) {
        call(calls % windows.size());
        ++calls;
        if (calls % 16 == 0) elapsed = SecondsSince(start);
      }
      return elapsed / calls;
    };
    const double ops = time_calls([&](size_t i) {
      (void)net->forward({windows[i].positions, windows[i].valid}, 1.0, /*hard=*/true);
    });
    std::vector<float> out;
    const double direct = time_calls([&](size_t i) {
      const int w = static_cast<int>(windows[i].valid.size(2));
      out.resize(static_cast<size_t>(batch) * dims.horizon * w * 2);
      fused.Predict(batch, w, positions[i].data(), valid[i].data(), out.data());
    });
    std::printf("| %d | %.1f | %.3f | %.3f | %.1fx | %.0f |\n", batch, width / windows.size(),
                1e3 * ops, 1e3 * direct, ops / direct, batch / direct);
    std::fflush(stdout);
    if (batch == 8) profiled = windows;
  }
  if (absl::GetFlag(FLAGS_profile) && !profiled.empty()) {
    PrintProfile("gst: 10 calls of batch 8, LibTorch ops", learner::ProfileOps([&] {
                   c10::InferenceMode inference;
                   for (size_t i = 0; i < 10; ++i) {
                     const predictor::Windows& w = profiled[i % profiled.size()];
                     (void)net->forward({w.positions, w.valid}, 1.0, /*hard=*/true);
                   }
                 }));
  }
  return absl::OkStatus();
}

absl::Status RunBenchLearner(const CommandContext& context) {
  const double seconds = absl::GetFlag(FLAGS_seconds);
  if (!(seconds > 0 && seconds <= 600)) {
    return absl::InvalidArgumentError(
        absl::StrCat("--seconds must be in (0, 600], got ", seconds));
  }
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  CROWDRL_ASSIGN_OR_RETURN(const v1::RunConfig base, ResolveRunConfig(context, {}));
  const bool bf16 = base.ppo().matmul_precision() == v1::PpoConfig::BF16;
  const PeakProbe peak = ProbePeak();
  // What the profile's product rate is held against: the probe of the kernel
  // the update uses.
  const double peak_used = policy::ActiveMatmulBackend() == policy::MatmulBackend::kOpenBlas
                               ? peak.openblas
                               : (bf16 && peak.onednn_bf16 > 0 ? peak.onednn_bf16
                                                               : peak.onednn_f32);
  std::printf(
      "matrix products: %s; ppo.matmul_precision %s\n"
      "peak probe, one 2400x512x512 product on this thread: oneDNN f32 %.1f, oneDNN bf16 %s, "
      "OpenBLAS %.1f GFLOP/s\n\n",
      policy::MatmulDescription().c_str(), EnumSpelling(base.ppo().matmul_precision()).c_str(),
      peak.onednn_f32,
      peak.onednn_bf16 > 0 ? absl::StrFormat("%.1f", peak.onednn_bf16).c_str() : "n/a",
      peak.openblas);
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
          ResolveRunConfig(context, {absl::StrCat("policy.kind=", kind),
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
      while (calls < 10 || SecondsSince(start) < seconds / 2) {
        policy::Act(net, obs, hidden, starts, false, &trainer->ppo().generator());
        ++calls;
      }
      const double act_s = SecondsSince(start);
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
  for (const auto& [kind, profile] : profiles) PrintProfile(kind, profile, peak_used);
  return absl::OkStatus();
}

absl::Status RunBenchTrain(const CommandContext& context) {
  InstallStopSignalHandlers();
  const int actors = absl::GetFlag(FLAGS_actors);
  const int64_t steps = absl::GetFlag(FLAGS_steps) > 0 ? absl::GetFlag(FLAGS_steps) : 48000;
  const std::string base =
      absl::StrCat(std::filesystem::temp_directory_path().string(), "/crowdrl-bench-train-",
                   getpid());
  struct Row {
    std::string mode;
    LocalRunResult result;
    double wall_s;
    int envs;
    // Samples per second the PPO update alone consumes: E x T over the mean
    // update time of the run's curves (0 when unknown).
    double learner_bound = 0.0;
    int update_threads = 1;
  };
  std::vector<Row> rows;
  for (const std::string& mode : absl::GetFlag(FLAGS_modes)) {
    CROWDRL_ASSIGN_OR_RETURN(v1::RunConfig config,
                             ResolveRunConfig(context, {absl::StrCat("distributed.mode=", mode),
                                                  absl::StrCat("ppo.total_env_steps=", steps),
                                                  "checkpoint.every_updates=0",
                                                  "checkpoint.every_seconds=0"}));
    CROWDRL_ASSIGN_OR_RETURN(const std::string split, SplitEnvs(config, actors));
    CROWDRL_ASSIGN_OR_RETURN(config, OverrideRunConfig(config, {split}));
    const std::string run_dir = absl::StrCat(base, "/", mode);
    std::error_code ec;
    std::filesystem::remove_all(run_dir, ec);
    const Clock::time_point start = Clock::now();
    LocalRunOptions local = LocalRunFlags(run_dir, actors);
    local.prefix = absl::StrCat("crowdrl bench train (", mode, ")");
    local.progress_interval_s = 5.0;
    CROWDRL_ASSIGN_OR_RETURN(LocalRunResult result, RunLocal(config, local));
    Row row{mode, result, SecondsSince(start), config.distributed().envs_per_actor()};
    if (absl::StatusOr<experiments::Curves> curves =
            experiments::ReadCurves(run_dir + "/curves.csv");
        curves.ok() && curves->columns.count("update_seconds") > 0) {
      const std::vector<double>& u = curves->columns.at("update_seconds");
      double sum = 0.0;
      for (double v : u) sum += v;
      if (!u.empty() && sum > 0) {
        row.learner_bound = static_cast<double>(config.ppo().num_envs()) *
                            config.ppo().num_steps() * static_cast<double>(u.size()) / sum;
      }
    }
    row.update_threads = learner::UpdateThreads(
        config.ppo(), config.distributed().mode() == v1::DistributedConfig::SYNC);
    rows.push_back(row);
    if (StopRequested()) break;
  }
  std::error_code ec;
  std::filesystem::remove_all(base, ec);
  std::string table =
      "| mode | actors | envs/actor | update threads | env steps | updates | wall (s) | "
      "env steps/s (whole run) | env steps/s (steady) | learner-only bound (env steps/s) | "
      "steady / bound | dropped chunks |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& r : rows) {
    int64_t dropped = 0;
    for (const auto& [reason, count] : r.result.final.dropped_by_reason) dropped += count;
    absl::StrAppendFormat(
        &table, "| %s | %d | %d | %d | %d | %d | %.1f | %.0f | %.0f | %.0f | %.2f | %d |\n",
        r.mode, actors, r.envs, r.update_threads, r.result.final.counters.env_steps,
        r.result.final.counters.updates, r.wall_s,
        r.result.final.counters.env_steps / std::max(1e-9, r.wall_s),
        r.result.steady_env_steps_per_s, r.learner_bound,
        r.learner_bound > 0 ? r.result.steady_env_steps_per_s / r.learner_bound : 0.0, dropped);
  }
  std::fputs(table.c_str(), stdout);
  const std::string out = absl::GetFlag(FLAGS_out);
  if (out.empty()) return absl::OkStatus();
  JsonWriter json;
  json.BeginObject().Field("actors", actors).Key("results").BeginArray();
  for (const Row& r : rows) {
    json.BeginObject()
        .Field("mode", r.mode)
        .Field("envs_per_actor", r.envs)
        .Key("env_steps").Int(r.result.final.counters.env_steps)
        .Key("updates").Int(r.result.final.counters.updates)
        .Field("wall_time_s", r.wall_s)
        .Field("env_steps_per_s", r.result.final.counters.env_steps / std::max(1e-9, r.wall_s))
        .Field("steady_env_steps_per_s", r.result.steady_env_steps_per_s)
        .Field("update_threads", r.update_threads)
        .Field("learner_only_env_steps_per_s", r.learner_bound)
        .EndObject();
  }
  json.EndArray().EndObject();
  return WriteText(out, json.str() + "\n");
}

}  // namespace crowdrl::cli
