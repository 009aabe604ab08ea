#include "actor/actor.h"

#include <torch/torch.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <thread>

#include "absl/base/thread_annotations.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "actor/actor_metrics.h"
#include "actor/chunk_outbox.h"
#include "actor/learner_client.h"
#include "actor/weights_mailbox.h"
#include "common/files.h"
#include "common/metrics.h"
#include "common/mutex.h"
#include "common/proto_json.h"
#include "common/security.h"
#include "common/signals.h"
#include "common/status_macros.h"
#include "common/stopwatch.h"
#include "config/config.h"
#include "config/enum_spelling.h"
#include "config/env_params.h"
#include "crowdrl/v1/results.pb.h"
#include "env/env_batch.h"
#include "env/seeds.h"
#include "policy/chunk_codec.h"
#include "policy/matmul_metrics.h"
#include "policy/policy.h"
#include "policy/rollout.h"
#include "policy/weights.h"

namespace crowdrl::actor {
namespace {

std::string GenerateActorId() {
  char host[256] = "host";
  gethostname(host, sizeof(host) - 1);
  std::random_device rd;
  const uint64_t r = (static_cast<uint64_t>(rd()) << 32) ^ rd();
  return absl::StrFormat("%s-%d-%016x", host, static_cast<int>(getpid()), r);
}

void Log(const std::string& id, const std::string& message) {
  std::fprintf(stderr, "crowdrl actor %s: %s\n", id.c_str(), message.c_str());
}

// What ended a session. kRefused: Register said INVALID_ARGUMENT, which
// retrying cannot change.
enum class SessionEnd { kTrainingDone, kStop, kBroken, kUnauthenticated, kRefused };

struct SessionResult {
  SessionEnd end = SessionEnd::kBroken;
  std::string why;
  bool progressed = false;  // a chunk was accepted (the backoff starts over)
};

SessionEnd EndOf(Registration::Outcome outcome) {
  switch (outcome) {
    case Registration::kTrainingDone:
      return SessionEnd::kTrainingDone;
    case Registration::kUnauthenticated:
      return SessionEnd::kUnauthenticated;
    case Registration::kRefused:
      return SessionEnd::kRefused;
    default:
      return SessionEnd::kBroken;
  }
}

}  // namespace

class Actor::Impl {
 public:
  explicit Impl(ActorOptions options) : options_(std::move(options)) {
    if (options_.actor_id.empty()) options_.actor_id = GenerateActorId();
  }

  absl::Status Run();
  ActorStats stats() const;
  absl::StatusOr<std::string> StartMetrics();

 private:
  // Register, set up the lease, stream until something ends the session,
  // tear down.
  SessionResult RunSession();
  absl::Status SetUpLease(const v1::Lease& lease);
  // Counts the session, resets outbox and mailbox; returns the re-sends.
  Resend StartSession();
  // Re-sends, then collects and sends a chunk per usable weights version.
  SessionEnd Stream(TrajectoryStream* stream, const Resend& resend, std::string* why);
  // Loads the mailbox's weights when newer than the ones acting.
  absl::Status LoadNewWeights();
  // T steps of all K envs as a chunk, recorded in the outbox.
  v1::TrajectoryChunk CollectChunk();
  // Writes one chunk once a credit is free; false when the stream broke.
  bool Send(TrajectoryStream* stream, const v1::TrajectoryChunk& chunk);
  void ReadAcks(TrajectoryStream* stream);

  const v1::DistributedConfig& distributed() const {
    return config_.has_distributed() ? config_.distributed() : defaults_.distributed();
  }
  bool ShouldStop() const {
    return StopRequested() ||
           (options_.max_seconds > 0 && SecondsSince(start_) > options_.max_seconds);
  }
  absl::Status WriteSummary() const;

  ActorOptions options_;
  ClientSecurity security_;  // loaded by Run()
  v1::RunConfig defaults_;   // until the first lease brings the run's config
  SteadyClock::time_point start_;

  // The current lease: its config, envs, network and collector (the session
  // loop's thread only).
  v1::Lease lease_;
  v1::RunConfig config_;
  std::unique_ptr<env::EnvBatch> envs_;
  std::unique_ptr<policy::RolloutCollector> collector_;
  policy::ActorCritic net_{nullptr};
  int64_t net_version_ = -1;
  int64_t next_sequence_ = 0;

  ChunkOutbox outbox_;
  WeightsMailbox mailbox_;
  std::unique_ptr<MetricsServer> metrics_server_;
  std::unique_ptr<ActorMetrics> metrics_;  // null without a metrics address
  std::unique_ptr<policy::MatmulMetrics> matmul_metrics_;  // likewise

  // The counters that are not the outbox's.
  mutable Mutex stats_mu_;
  ActorStats stats_ ABSL_GUARDED_BY(stats_mu_);
};

ActorStats Actor::Impl::stats() const {
  ActorStats s;
  {
    MutexLock lock(&stats_mu_);
    s = stats_;
  }
  s.chunks = outbox_.counts();
  return s;
}

absl::StatusOr<std::string> Actor::Impl::StartMetrics() {
  if (metrics_server_ == nullptr && !options_.metrics_address.empty()) {
    CROWDRL_ASSIGN_OR_RETURN(metrics_server_, MetricsServer::Start(options_.metrics_address));
    metrics_ = std::make_unique<ActorMetrics>(metrics_server_->registry());
    matmul_metrics_ = std::make_unique<policy::MatmulMetrics>(metrics_server_->registry());
  }
  return metrics_server_ != nullptr ? metrics_server_->address() : std::string();
}

absl::Status Actor::Impl::SetUpLease(const v1::Lease& lease) {
  CROWDRL_RETURN_IF_ERROR(ValidateRunConfig(lease.config()));
  if (lease.num_envs() < 1 || lease.num_envs() > env::kMaxEnvsPerActor) {
    return absl::InvalidArgumentError(absl::StrCat("the lease asks for ", lease.num_envs(),
                                                   " envs, outside [1, ",
                                                   env::kMaxEnvsPerActor, "]"));
  }
  lease_ = lease;
  config_ = lease.config();
  const uint32_t run_seed = config_.seed();
  const uint32_t stream = lease.seed_stream();
  envs_ = std::make_unique<env::EnvBatch>(
      lease.num_envs(), ToEnvParams(config_.env()), ToRewardParams(config_.reward()),
      [run_seed, stream](int env_index, int64_t episode) {
        return env::ActorSeed(run_seed, stream, env_index, episode);
      });
  envs_->Reset();
  CROWDRL_ASSIGN_OR_RETURN(net_, policy::MakeNetwork(config_));
  net_version_ = -1;
  collector_ = std::make_unique<policy::RolloutCollector>(
      envs_.get(), net_->dims().gru_hidden, policy::SamplingSeed(run_seed, stream));
  return absl::OkStatus();
}

Resend Actor::Impl::StartSession() {
  {
    MutexLock lock(&stats_mu_);
    stats_.sessions += 1;
    if (stats_.sessions > 1) {
      stats_.reconnects += 1;
      if (metrics_ != nullptr) metrics_->RecordReconnect();
    }
  }
  Resend resend =
      outbox_.BeginSession(lease_.lease_id(), lease_.actor_slot(), config_.distributed().credits());
  if (metrics_ != nullptr) {
    metrics_->RecordLost("undeliverable", resend.undeliverable);
    metrics_->RecordResent(static_cast<int>(resend.chunks.size()));
  }
  mailbox_.Reset();
  Log(options_.actor_id,
      absl::StrFormat(
          "registered: slot %d, seed stream %u, %d envs, learner at version %d, %s mode",
          lease_.actor_slot(), lease_.seed_stream(), lease_.num_envs(), lease_.policy_version(),
          EnumSpelling(config_.distributed().mode())));
  return resend;
}

void Actor::Impl::ReadAcks(TrajectoryStream* stream) {
  v1::ChunkAck ack;
  while (stream->Read(&ack)) {
    const AckEffect effect = outbox_.OnAck(ack);
    if (ack.send_more()) mailbox_.Poke();  // a sync-mode waiter may go on
    if (metrics_ == nullptr) continue;
    if (effect.kind == AckEffect::kAccepted) metrics_->RecordAccepted();
    if (effect.kind == AckEffect::kLost) metrics_->RecordLost(effect.lost_reason);
  }
  outbox_.MarkBroken();
}

bool Actor::Impl::Send(TrajectoryStream* stream, const v1::TrajectoryChunk& chunk) {
  const absl::Duration timeout = absl::Seconds(distributed().rpc_timeout_s());
  if (!outbox_.AcquireCredit(timeout, [this] { return ShouldStop(); })) return false;
  return stream->Write(chunk);
}

absl::Status Actor::Impl::LoadNewWeights() {
  std::string bytes;
  const int64_t version = mailbox_.TakeIfNewer(net_version_, &bytes);
  if (version < 0) return absl::OkStatus();
  const absl::Status loaded = policy::DeserializeWeights(bytes, net_);
  if (!loaded.ok()) {
    return absl::DataLossError(absl::StrCat("weights of version ", version, ": ", loaded.message()));
  }
  net_version_ = version;
  if (metrics_ != nullptr) metrics_->SetPolicyVersion(version);
  MutexLock lock(&stats_mu_);
  stats_.weight_updates += 1;
  stats_.last_version = version;
  return absl::OkStatus();
}

v1::TrajectoryChunk Actor::Impl::CollectChunk() {
  policy::RolloutInfo info;
  const policy::RolloutBatch batch = collector_->Collect(net_, config_.ppo().num_steps(), &info);
  v1::TrajectoryChunk chunk = policy::EncodeChunk(batch, info);
  chunk.set_actor_slot(lease_.actor_slot());
  chunk.set_lease_id(lease_.lease_id());
  chunk.set_sequence(next_sequence_++);
  chunk.set_policy_version(net_version_);
  const int64_t env_steps = batch.steps() * batch.envs();
  if (metrics_ != nullptr) {
    metrics_->RecordChunk(chunk, ChunkReport{env_steps, &info.env_step_seconds,
                                             &info.inference_call_seconds, info.term_sums,
                                             info.risk_sum});
    matmul_metrics_->Sync();
  }
  {
    MutexLock lock(&stats_mu_);
    stats_.env_steps += env_steps;
    stats_.episodes += static_cast<int64_t>(info.finished.size());
  }
  outbox_.Add(chunk);
  return chunk;
}

SessionEnd Actor::Impl::Stream(TrajectoryStream* stream, const Resend& resend,
                               std::string* why) {
  // Chunks from earlier sessions go first.
  for (const v1::TrajectoryChunk& c : resend.chunks) {
    if (!Send(stream, c)) {
      if (ShouldStop()) return SessionEnd::kStop;
      *why = "the trajectory stream broke while re-sending";
      return SessionEnd::kBroken;
    }
  }
  const double rpc_timeout = distributed().rpc_timeout_s();
  const bool sync = config_.distributed().mode() == v1::DistributedConfig::SYNC;
  int64_t last_sent_version = -1;
  int64_t last_sent_sequence = -1;
  // Any weights do at first; in sync mode then only a version newer than the
  // one of the last chunk, or the same one when the learner asked for more.
  const auto usable = [&](int64_t version) {
    return !sync || version > last_sent_version ||
           (last_sent_sequence >= 0 && outbox_.more_wanted_sequence() == last_sent_sequence);
  };
  while (true) {
    if (ShouldStop()) return SessionEnd::kStop;
    switch (mailbox_.Wait(usable, absl::Seconds(rpc_timeout), [this] { return ShouldStop(); })) {
      case WeightsMailbox::Wake::kDone:
        *why = "the learner finished the run";
        return SessionEnd::kTrainingDone;
      case WeightsMailbox::Wake::kBroken:
        *why = mailbox_.why();
        return SessionEnd::kBroken;
      case WeightsMailbox::Wake::kStopped:
        return SessionEnd::kStop;
      case WeightsMailbox::Wake::kTimeout:
        *why = absl::StrFormat("no new policy version within %.0f s", rpc_timeout);
        return SessionEnd::kBroken;
      case WeightsMailbox::Wake::kReady:
        break;
    }
    if (const absl::Status loaded = LoadNewWeights(); !loaded.ok()) {
      *why = std::string(loaded.message());
      return SessionEnd::kBroken;
    }
    const v1::TrajectoryChunk chunk = CollectChunk();
    if (!Send(stream, chunk)) {
      if (ShouldStop()) return SessionEnd::kStop;
      *why = "the trajectory stream broke";
      return SessionEnd::kBroken;
    }
    last_sent_version = net_version_;
    last_sent_sequence = chunk.sequence();
  }
}

SessionResult Actor::Impl::RunSession() {
  SessionResult result;
  LearnerClient client(LearnerClient::MakeChannel(options_.learner_address, security_,
                                                  distributed().max_message_bytes()),
                       &security_);
  v1::RegisterRequest request;
  request.set_actor_id(options_.actor_id);
  {
    MutexLock lock(&stats_mu_);
    request.set_incarnation(stats_.sessions);
  }
  request.set_num_envs(options_.num_envs);
  const Registration registration = client.Register(request, distributed().rpc_timeout_s());
  if (registration.outcome != Registration::kLeased) {
    result.end = EndOf(registration.outcome);
    result.why = registration.why;
    return result;
  }
  if (const absl::Status ok = SetUpLease(registration.lease); !ok.ok()) {
    result.why = absl::StrCat("unusable lease: ", ok.message());
    return result;
  }
  const Resend resend = StartSession();

  grpc::ClientContext watch_context;
  std::thread watcher([&] { client.WatchWeights(&watch_context, lease_.actor_slot(), &mailbox_); });
  grpc::ClientContext stream_context;
  std::unique_ptr<TrajectoryStream> stream =
      client.OpenTrajectories(&stream_context, lease_.lease_id());
  std::thread ack_reader([&] { ReadAcks(stream.get()); });

  result.end = Stream(stream.get(), resend, &result.why);

  // Tear down: a finished run closes the stream politely (its last acks
  // still arrive); anything else cancels.
  if (result.end == SessionEnd::kTrainingDone || result.end == SessionEnd::kStop) {
    stream->WritesDone();
    outbox_.WaitDrained(absl::Seconds(2));
  }
  stream_context.TryCancel();
  ack_reader.join();
  stream->Finish();
  watch_context.TryCancel();
  watcher.join();
  result.progressed = outbox_.progressed();
  return result;
}

absl::Status Actor::Impl::Run() {
  start_ = SteadyClock::now();
  if (options_.learner_address.empty()) {
    return absl::InvalidArgumentError("--learner must be HOST:PORT of the learner");
  }
  CROWDRL_ASSIGN_OR_RETURN(security_, LoadClientSecurity(options_.security));
  CROWDRL_ASSIGN_OR_RETURN(defaults_, LoadRunConfig("", {}));
  torch::set_num_threads(1);
  InstallStopSignalHandlers();
  CROWDRL_ASSIGN_OR_RETURN(const std::string metrics_address, StartMetrics());
  if (!metrics_address.empty()) {
    Log(options_.actor_id, absl::StrCat("metrics on http://", metrics_address, "/metrics"));
  }
  std::mt19937_64 jitter_rng(std::random_device{}());
  int failures = 0;
  while (true) {
    const SessionResult session = RunSession();
    if (session.end == SessionEnd::kTrainingDone) {
      MutexLock lock(&stats_mu_);
      stats_.training_done = true;
      Log(options_.actor_id, session.why);
      break;
    }
    if (session.end == SessionEnd::kUnauthenticated || session.end == SessionEnd::kRefused) {
      Log(options_.actor_id, session.why);
      WriteSummary().IgnoreError();
      return session.end == SessionEnd::kUnauthenticated
                 ? absl::UnauthenticatedError(session.why)
                 : absl::InvalidArgumentError(session.why);
    }
    if (session.end == SessionEnd::kStop || ShouldStop()) break;
    // Capped exponential backoff with jitter, from the start again after a
    // session that made progress.
    failures = session.progressed ? 1 : failures + 1;
    const v1::DistributedConfig& d = distributed();
    const double base =
        std::min(d.reconnect_max_s(), d.reconnect_initial_s() * std::pow(2.0, failures - 1));
    const double delay = base * std::uniform_real_distribution<double>(0.5, 1.0)(jitter_rng);
    Log(options_.actor_id, absl::StrFormat("%s; reconnecting in %.2f s", session.why, delay));
    const SteadyClock::time_point wait_start = SteadyClock::now();
    while (SecondsSince(wait_start) < delay && !ShouldStop()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (ShouldStop()) break;
  }
  const int abandoned = outbox_.AbandonAll("unacknowledged_at_exit");
  if (metrics_ != nullptr) metrics_->RecordLost("unacknowledged_at_exit", abandoned);
  const ActorStats s = stats();
  Log(options_.actor_id,
      absl::StrFormat("done: %d env steps, %d chunks sent (%d accepted, %d re-sent, %d lost), "
                      "%d reconnects, last version %d",
                      s.env_steps, s.chunks.chunks_sent, s.chunks.chunks_accepted,
                      s.chunks.chunks_resent, s.chunks.chunks_lost, s.reconnects, s.last_version));
  return WriteSummary();
}

absl::Status Actor::Impl::WriteSummary() const {
  if (options_.summary_path.empty()) return absl::OkStatus();
  const ActorStats s = stats();
  const OutboxCounts& c = s.chunks;
  v1::ActorSummary out;
  out.set_actor_id(options_.actor_id);
  out.set_env_steps(static_cast<double>(s.env_steps));
  out.set_episodes(SaturatingInt32(s.episodes));
  out.set_chunks_sent(SaturatingInt32(c.chunks_sent));
  out.set_chunks_resent(SaturatingInt32(c.chunks_resent));
  out.set_chunks_accepted(SaturatingInt32(c.chunks_accepted));
  out.set_accepted_env_steps(static_cast<double>(c.accepted_env_steps));
  out.set_chunks_duplicate(SaturatingInt32(c.chunks_duplicate));
  out.set_chunks_lost(SaturatingInt32(c.chunks_lost));
  out.set_sessions(SaturatingInt32(s.sessions));
  out.set_reconnects(SaturatingInt32(s.reconnects));
  out.set_weight_updates(SaturatingInt32(s.weight_updates));
  out.set_last_version(SaturatingInt32(s.last_version));
  out.set_training_done(s.training_done);
  for (const auto& [reason, count] : c.lost_by_reason) {
    (*out.mutable_lost_by_reason())[reason] = SaturatingInt32(count);
  }
  return WriteProtoJson(options_.summary_path, out);
}

Actor::Actor(ActorOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
Actor::~Actor() = default;
absl::Status Actor::Run() { return impl_->Run(); }
ActorStats Actor::stats() const { return impl_->stats(); }
absl::StatusOr<std::string> Actor::StartMetrics() { return impl_->StartMetrics(); }

}  // namespace crowdrl::actor
