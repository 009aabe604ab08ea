// Learner's files in its run directory: starting a run or resuming the
// newest usable checkpoint (Prepare), the checkpoints, curves.csv, the state
// file and summary.json. The training loop is in learner.cc.
#include "learner/learner.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "absl/strings/str_cat.h"
#include "common/files.h"
#include "common/proto_json.h"
#include "common/status_macros.h"
#include "common/stopwatch.h"
#include "config/config.h"
#include "config/enum_spelling.h"
#include "config/env_params.h"
#include "env/crowd_env.h"
#include "env/seeds.h"

namespace crowdrl::learner {
namespace {

using Clock = SteadyClock;

}  // namespace

absl::Status Learner::Prepare() {
  const std::string& dir = dir_.root();
  // One learner per run directory: a second one (a restarted pod while the
  // old one still checkpoints, a grid cell run twice) is refused.
  CROWDRL_RETURN_IF_ERROR(dir_.Acquire());
  const std::optional<std::string> latest = LatestCheckpoint(dir);
  if (latest.has_value() && !options_.resume) {
    return absl::FailedPreconditionError(absl::StrCat(
        "run directory ", dir, " already holds checkpoints (newest ", *latest,
        "): pass --resume to continue that run, or choose another --run_dir"));
  }
  CROWDRL_ASSIGN_OR_RETURN(const PersistedState state, dir_.ReadState());
  const char* validation_header = best_.validation_header();
  int64_t version = 0;
  if (options_.resume && latest.has_value()) {
    CROWDRL_ASSIGN_OR_RETURN(const std::string restored_from, RestoreNewestUsable());
    resumed_ = true;
    last_checkpoint_ = restored_from;
    CROWDRL_RETURN_IF_ERROR(dir_.TruncateTo(counters_.updates, validation_header));
    std::fprintf(stderr,
                 "crowdrl learner: resuming from %s: update %lld, %lld env steps, version %lld\n",
                 restored_from.c_str(), static_cast<long long>(counters_.updates),
                 static_cast<long long>(counters_.env_steps),
                 static_cast<long long>(counters_.policy_version));
    version = counters_.policy_version;
    best_.Restore();
  } else {
    if (options_.resume) {
      std::fprintf(stderr, "crowdrl learner: no checkpoint in %s; starting a new run\n",
                   dir_.checkpoints().c_str());
    }
    CROWDRL_RETURN_IF_ERROR(dir_.StartFresh(validation_header));
    if (const std::string& init = config_.policy().init_checkpoint(); !init.empty()) {
      CROWDRL_ASSIGN_OR_RETURN(const TrainingCounters source,
                               LoadInitialWeights(config_, &ppo_.net()));
      std::fprintf(stderr,
                   "crowdrl learner: new run starting from the weights of %s (update %lld, "
                   "%lld env steps of its run)\n",
                   init.c_str(), static_cast<long long>(source.updates),
                   static_cast<long long>(source.env_steps));
    }
  }
  // A version this run dir has seen before gets a new number, so chunks made
  // by a previous learner's weights are recognised as stale.
  if (state.version_high >= 0) version = std::max(version, state.version_high) + 1;
  counters_.policy_version = version;
  version_high_ = version;
  leases_issued_ = state.leases_issued;
  CROWDRL_RETURN_IF_ERROR(WriteFileAtomically(dir_.config(), ConfigToText(config_)));
  CROWDRL_RETURN_IF_ERROR(WriteState());
  CROWDRL_RETURN_IF_ERROR(dir_.RemoveSummary());

  HubOptions hub;
  hub.config = config_;
  hub.obs_dim = env::CrowdEnv::ObservationSize(ToEnvParams(config_.env()));
  hub.gru_hidden = ppo_.net()->dims().gru_hidden;
  hub.max_envs_per_actor = env::kMaxEnvsPerActor;
  hub.initial_version = version;
  hub.leases_issued = leases_issued_;
  hub.persist_leases = [this](uint64_t issued) {
    leases_issued_ = issued;
    if (issued == env::kSeedStreams + 1) {
      std::fprintf(stderr,
                   "crowdrl learner: warning: more than %u seed streams granted; episode "
                   "seeds start to repeat (env/seeds.h)\n",
                   env::kSeedStreams);
    }
    return WriteState();
  };
  if (!options_.metrics_address.empty()) {
    CROWDRL_ASSIGN_OR_RETURN(metrics_server_, MetricsServer::Start(options_.metrics_address));
    metrics_ = std::make_unique<LearnerMetrics>(metrics_server_->registry());
    matmul_metrics_ = std::make_unique<policy::MatmulMetrics>(metrics_server_->registry());
    metrics_->SetPolicyVersion(version);
    hub.metrics = metrics_.get();
  }
  hub_ = std::make_unique<LearnerHub>(std::move(hub));
  CROWDRL_ASSIGN_OR_RETURN(server_, LearnerServer::Start(options_.listen, hub_.get(),
                                                               options_.security.get()));
  Publish();
  start_ = last_checkpoint_time_ = Clock::now();
  return absl::OkStatus();
}

absl::StatusOr<std::string> Learner::RestoreNewestUsable() {
  std::vector<FailedCheckpoint> failed;
  absl::StatusOr<std::string> restored = LoadNewestUsable(
      dir_.checkpoints(),
      [this](const std::string& path) -> absl::Status {
        // A partly loaded checkpoint is overwritten by the next load.
        CROWDRL_ASSIGN_OR_RETURN(
            const CheckpointContents contents,
            LoadCheckpoint(path, &ppo_.net(), &ppo_.optimizer(), &ppo_.generator()));
        counters_ = contents.counters;
        if (ReturnScaler* scaler = ppo_.return_scaler(); scaler != nullptr) {
          // A run that turned return scaling on at resume starts the statistics afresh.
          scaler->set_stats(contents.return_stats.value_or(RunningMeanStd{}));
        }
        return absl::OkStatus();
      },
      &failed);
  // Unreadable newer checkpoints are moved aside: kept for a post-mortem, no
  // longer counted by keep_last nor tried again.
  for (const FailedCheckpoint& f : failed) {
    const std::string aside = f.path + ".unusable";
    std::error_code ec;
    std::filesystem::rename(f.path, aside, ec);
    std::fprintf(stderr, "crowdrl learner: warning: %s; moved to %s%s\n",
                 std::string(f.error.message()).c_str(), aside.c_str(),
                 ec ? " (rename failed)" : "");
  }
  return restored;
}

absl::Status Learner::WriteState() {
  MutexLock lock(&state_mu_);
  return dir_.WriteState(PersistedState{version_high_.load(), leases_issued_.load()});
}

absl::Status Learner::AppendCurve(const PpoStats& s, const std::vector<v1::EpisodeOutcome>& eps,
                                  double mean_lag, int chunks) {
  const OutcomeCounts outcomes = CountOutcomes(eps);
  const double n = std::max<double>(1.0, static_cast<double>(eps.size()));
  CurveRow row;
  row.update = counters_.updates;
  row.policy_version = counters_.policy_version;
  row.env_steps = counters_.env_steps;
  row.wall_time_s = SecondsSince(start_);
  row.env_steps_per_s =
      (counters_.env_steps - start_env_steps_) / std::max(1e-9, row.wall_time_s);
  row.stats = s;
  row.chunks = chunks;
  row.mean_policy_lag = mean_lag;
  row.episodes = static_cast<int64_t>(eps.size());
  row.mean_return = outcomes.returns / n;
  row.success_rate = outcomes.reach_goal / n;
  row.collision_rate = outcomes.collision / n;
  row.timeout_rate = outcomes.timeout / n;
  for (const auto& [reason, count] : dropped_) row.dropped_chunks += count;
  return dir_.AppendCurve(row);
}

absl::Status Learner::WriteCheckpoint() {
  const std::string dir = dir_.checkpoints();
  const std::string path = CheckpointPath(dir, counters_.updates);
  const ReturnScaler* scaler = ppo_.return_scaler();
  CROWDRL_RETURN_IF_ERROR(SaveCheckpoint(path, config_, counters_, ppo_.net(),
                                         &ppo_.optimizer(), &ppo_.generator(),
                                         scaler != nullptr ? &scaler->stats() : nullptr));
  CROWDRL_RETURN_IF_ERROR(PruneCheckpoints(dir, config_.checkpoint().keep_last()));
  last_checkpoint_ = path;
  last_checkpoint_time_ = Clock::now();
  return absl::OkStatus();
}

absl::Status Learner::WriteSummary(const absl::Status& run_status) {
  const HubCounters hub = hub_->counters();
  const double wall = SecondsSince(start_);
  v1::RunSummary s;
  s.set_status(run_status.ok() ? std::string("ok") : run_status.ToString());
  s.set_mode(EnumSpelling(config_.distributed().mode()));
  s.set_updates(SaturatingInt32(counters_.updates));
  s.set_env_steps(static_cast<double>(counters_.env_steps));
  s.set_policy_version(SaturatingInt32(counters_.policy_version));
  s.set_resumed(resumed_);
  s.set_wall_time_s(wall);
  s.set_env_steps_per_s(static_cast<double>(counters_.env_steps - start_env_steps_) /
                        std::max(1e-9, wall));
  s.set_chunks_received(SaturatingInt32(hub.chunks_received));
  s.set_bytes_received(static_cast<double>(hub.bytes_received));
  s.set_chunks_used(SaturatingInt32(chunks_used_));
  s.set_chunks_partly_used(SaturatingInt32(assembler_.partial_chunks()));
  s.set_chunks_unused_at_stop(SaturatingInt32(static_cast<int64_t>(assembler_.pending_chunks())));
  s.set_leases_granted(SaturatingInt32(hub.leases_granted));
  s.set_leases_expired(SaturatingInt32(hub.leases_expired));
  s.set_leases_evicted(SaturatingInt32(hub.leases_evicted));
  s.set_registers_refused(SaturatingInt32(hub.registers_refused));
  s.set_seed_streams_reused(SaturatingInt32(hub.seed_streams_reused));
  s.set_last_checkpoint(last_checkpoint_);
  best_.AddSummaryFields(&s);
  auto by_reason = [](const auto& counts, google::protobuf::Map<std::string, int32_t>* out) {
    for (const auto& [reason, count] : counts) (*out)[reason] = SaturatingInt32(count);
  };
  by_reason(dropped_, s.mutable_dropped());
  by_reason(hub.rejected_by_reason, s.mutable_rejected());
  by_reason(hub.unauthenticated_by_reason, s.mutable_unauthenticated());
  by_reason(hub.streams_cut_by_reason, s.mutable_streams_cut());
  return WriteProtoJson(dir_.summary(), s);
}

}  // namespace crowdrl::learner
