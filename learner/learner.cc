#include "learner/learner.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>

#include "common/signals.h"
#include "common/status_macros.h"
#include "common/stopwatch.h"
#include "config/config.h"
#include "policy/chunk_codec.h"
#include "policy/policy.h"
#include "policy/weights.h"

namespace crowdrl::learner {
namespace {

using Clock = SteadyClock;

constexpr int kRecentEpisodes = 100;

}  // namespace

std::optional<std::string> LatestCheckpoint(const std::string& run_dir) {
  const std::vector<std::string> all = ListCheckpoints(RunDirectory(run_dir).checkpoints());
  if (all.empty()) return std::nullopt;
  return all.back();
}

Learner::Learner(const v1::RunConfig& config, LearnerOptions options, policy::ActorCritic net)
    : config_(config),
      options_(std::move(options)),
      dir_(options_.run_dir),
      ppo_(net, config.ppo(), config.seed(),
           UpdateThreads(config.ppo(), config.distributed().mode() == v1::DistributedConfig::SYNC)),
      assembler_(
          config,
          [this](RolloutBatch* batch, uint64_t lease) { ppo_.ScaleRewards(batch, lease); },
          [this] { return hub_->StreamingLeaseEnvs(); }),
      best_(config_, dir_) {}

Learner::~Learner() {
  best_.Abandon();
  if (server_ != nullptr) server_->Shutdown(0.0);
}

absl::StatusOr<std::unique_ptr<Learner>> Learner::Create(const v1::RunConfig& config,
                                                         LearnerOptions options) {
  CROWDRL_RETURN_IF_ERROR(ValidateRunConfig(config));
  if (options.run_dir.empty()) {
    return absl::InvalidArgumentError("the learner needs a run directory (--run_dir)");
  }
  if (options.torch_threads > 0) torch::set_num_threads(options.torch_threads);
  CROWDRL_ASSIGN_OR_RETURN(policy::ActorCritic net, policy::MakeNetwork(config));
  std::unique_ptr<Learner> learner(new Learner(config, std::move(options), net));
  CROWDRL_RETURN_IF_ERROR(learner->Prepare());
  return learner;
}

void Learner::SyncMetrics() {
  if (metrics_ == nullptr) return;
  metrics_->SetGauges(hub_->queue_depth(), hub_->counters().bound_streams,
                      SecondsSince(last_checkpoint_time_));
  matmul_metrics_->Sync();
}

void Learner::CountDropped(ChunkRefusal refusal, int64_t chunks) {
  const std::string reason = ReasonName(refusal);
  dropped_[reason] += chunks;
  if (metrics_ != nullptr) metrics_->OnChunksDropped(reason, chunks);
}

void Learner::Publish() {
  hub_->Publish(counters_.policy_version, policy::SerializeWeights(ppo_.net()));
}

void Learner::Ack(const QueuedChunk& q, bool accepted, int code, const std::string& reason,
                  int64_t env_steps, bool send_more) {
  v1::ChunkAck ack;
  ack.set_sequence(q.chunk.sequence());
  ack.set_accepted(accepted);
  ack.set_code(code);
  ack.set_reason(reason);
  ack.set_credits(config_.distributed().credits());
  ack.set_env_steps(env_steps);
  ack.set_send_more(send_more);
  q.sink->Send(ack);
}

void Learner::Drop(const QueuedChunk& q, ChunkRefusal refusal) {
  CountDropped(refusal, 1);
  Ack(q, false, static_cast<int>(absl::StatusCode::kFailedPrecondition), ReasonName(refusal), 0);
}

void Learner::Process(QueuedChunk q) {
  const BatchAssembler::Decision d = assembler_.Add(q.chunk, counters_.policy_version);
  if (!d.used) return Drop(q, d.drop_reason);
  chunks_used_ += 1;
  if (metrics_ != nullptr) metrics_->OnChunkUsed();
  Ack(q, true, 0, "", config_.ppo().num_steps() * d.envs_taken, d.send_more);
}

absl::Status Learner::Update() {
  BatchAssembler::Batch taken = assembler_.Take();
  const RolloutBatch& batch = taken.rollout;
  std::vector<v1::EpisodeOutcome>& episodes = taken.episodes;
  const int chunks = taken.chunks;
  ppo_.SetLearningRate(ppo_.LearningRate(counters_.env_steps));
  const PpoStats stats = ppo_.Update(batch);
  if (stats.skipped) {
    // Nothing of this batch is trained on, nor its episodes counted; the
    // unchanged weights go out under a new version so sync actors move on.
    CountDropped(ChunkRefusal::kNonFiniteUpdate, chunks);
    std::fprintf(stderr,
                 "crowdrl learner: ERROR: update %lld skipped, its %d chunks discarded: %s; "
                 "weights unchanged (chunks_dropped_total{reason=\"non_finite_update\"})\n",
                 static_cast<long long>(counters_.updates + 1), chunks, stats.skip_reason.c_str());
    counters_.policy_version += 1;
    version_high_ = counters_.policy_version;
    Publish();
    SyncMetrics();
    return WriteState();
  }
  counters_.updates += 1;
  counters_.env_steps += batch.steps() * batch.envs();
  counters_.policy_version += 1;
  version_high_ = counters_.policy_version;
  for (const v1::EpisodeOutcome& e : episodes) {
    recent_.push_back(e);
    if (recent_.size() > kRecentEpisodes) recent_.pop_front();
  }
  Publish();
  CROWDRL_RETURN_IF_ERROR(best_.AfterUpdate(ppo_.net(), counters_, episodes));
  CROWDRL_RETURN_IF_ERROR(WriteState());
  CROWDRL_RETURN_IF_ERROR(AppendCurve(stats, episodes, taken.mean_lag, chunks));
  const int every = config_.checkpoint().every_updates();
  if (every > 0 && counters_.updates % every == 0) CROWDRL_RETURN_IF_ERROR(WriteCheckpoint());

  LearnerProgress p;
  p.counters = counters_;
  p.budget_env_steps = config_.ppo().total_env_steps();
  p.wall_s = SecondsSince(start_);
  p.env_steps_per_s = (counters_.env_steps - start_env_steps_) / std::max(1e-9, p.wall_s);
  // Outcome rates and mean return of the last kRecentEpisodes episodes.
  const OutcomeCounts recent_outcomes = CountOutcomes(recent_);
  const double recent_n = std::max<double>(1.0, static_cast<double>(recent_.size()));
  p.recent_episodes = static_cast<int64_t>(recent_.size());
  p.recent_return = recent_outcomes.returns / recent_n;
  p.recent_success = recent_outcomes.reach_goal / recent_n;
  p.chunks_used = chunks_used_;
  p.dropped_by_reason = dropped_;
  p.connected_actors = hub_->counters().bound_streams;
  p.last = stats;
  {
    MutexLock lock(&progress_mu_);
    progress_ = p;
  }
  if (metrics_ != nullptr) {
    UpdateMetrics m;
    m.policy_version = counters_.policy_version;
    m.env_steps = batch.steps() * batch.envs();
    m.stats = stats;
    m.lags = std::move(taken.lags);
    m.episodes = std::move(episodes);
    m.success_rate = p.recent_success;
    m.collision_rate = recent_outcomes.collision / recent_n;
    m.timeout_rate = recent_outcomes.timeout / recent_n;
    metrics_->OnUpdate(m);
    SyncMetrics();
  }
  if (options_.on_update) options_.on_update(p);
  return absl::OkStatus();
}

absl::Status Learner::Run() {
  if (options_.wait_for_actors > 0) {
    const Clock::time_point wait_start = Clock::now();
    while (hub_->counters().live_leases < options_.wait_for_actors && !StopRequested() &&
           SecondsSince(wait_start) < options_.wait_for_actors_s) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    const int live = hub_->counters().live_leases;
    if (live < options_.wait_for_actors && !StopRequested()) {
      std::fprintf(stderr,
                   "crowdrl learner: warning: %d of %d actors registered within %.0f s; "
                   "training with those\n",
                   live, options_.wait_for_actors, options_.wait_for_actors_s);
    }
  }
  start_ = Clock::now();
  start_env_steps_ = counters_.env_steps;
  const int64_t budget = config_.ppo().total_env_steps();
  const double every_s = config_.checkpoint().every_seconds();
  int64_t updates_here = 0;
  int64_t checkpointed_at = resumed_ ? counters_.updates : -1;
  Clock::time_point last_expiry_check = Clock::now();
  const auto lease_max_age = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(2.0 * config_.distributed().rpc_timeout_s()));
  absl::Status status = absl::OkStatus();
  while (counters_.env_steps < budget &&
         (options_.max_updates == 0 || updates_here < options_.max_updates)) {
    if (StopRequested()) {
      std::fprintf(stderr, "crowdrl learner: stop requested (signal %d); checkpointing\n",
                   StopSignal());
      break;
    }
    QueuedChunk q;
    if (hub_->Pop(&q, std::chrono::milliseconds(100))) {
      Process(std::move(q));
    } else {
      SyncMetrics();  // idle: keep queue depth, actors and checkpoint age fresh
    }
    if (SecondsSince(last_expiry_check) > 1.0) {
      // A lease whose actor never opened its stream would hold its slot for
      // good (and, in sync mode, be counted as envs still to come).
      hub_->ExpireUnstreamedLeases(lease_max_age);
      last_expiry_check = Clock::now();
    }
    if (assembler_.full()) {
      status = Update();
      if (!status.ok()) break;
      ++updates_here;
      if (last_checkpoint_ == CheckpointPath(dir_.checkpoints(), counters_.updates)) {
        checkpointed_at = counters_.updates;
      }
    }
    if (every_s > 0 && SecondsSince(last_checkpoint_time_) > every_s &&
        checkpointed_at != counters_.updates) {
      status = WriteCheckpoint();
      if (!status.ok()) break;
      checkpointed_at = counters_.updates;
    }
  }
  if (status.ok() && checkpointed_at != counters_.updates && counters_.updates > 0) {
    status = WriteCheckpoint();
  }
  if (!status.ok()) {
    // The run directory failed (unwritable, full, removed): stop rather than
    // train on without checkpoints or curves. The actors are not told the run
    // finished: they keep reconnecting until a learner resumes the run.
    std::fprintf(stderr,
                 "crowdrl learner: stopping: %s; the newest checkpoint is %s; fix the run "
                 "directory and restart with --resume\n",
                 std::string(status.message()).c_str(),
                 last_checkpoint_.empty() ? "none" : last_checkpoint_.c_str());
    best_.Abandon();  // a validation still running: its result is lost
    server_->Shutdown(0.0);
    WriteSummary(status).IgnoreError();
    return status;
  }
  hub_->FinishTraining();
  // Tell the actors; give them a moment to disconnect by themselves.
  const Clock::time_point drain_start = Clock::now();
  while (true) {
    for (const QueuedChunk& q : hub_->Drain()) {
      Ack(q, false, static_cast<int>(absl::StatusCode::kFailedPrecondition),
          ReasonName(ChunkRefusal::kTrainingDone), 0);
    }
    if (hub_->counters().open_streams == 0 || SecondsSince(drain_start) > options_.drain_s) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  SyncMetrics();
  server_->Shutdown(1.0);
  // The final weights' validation ran while the actors were told and left.
  status = best_.Finish();
  const absl::Status summary = WriteSummary(status);
  return status.ok() ? summary : status;
}

LearnerProgress Learner::progress() const {
  MutexLock lock(&progress_mu_);
  return progress_;
}

}  // namespace crowdrl::learner
