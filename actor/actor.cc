#include "actor/actor.h"

#include <grpcpp/grpcpp.h>
#include <torch/torch.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <random>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "common/config.h"
#include "common/files.h"
#include "common/json_writer.h"
#include "common/metrics.h"
#include "common/protocol.h"
#include "common/security.h"
#include "common/status_macros.h"
#include "common/signals.h"
#include "common/stopwatch.h"
#include "crowdrl/v1/learner.grpc.pb.h"
#include "env/env_batch.h"
#include "env/seeds.h"
#include "policy/chunk_codec.h"
#include "policy/policy.h"
#include "policy/rollout.h"
#include "policy/weights.h"

namespace crowdrl::actor {
namespace {

using Clock = SteadyClock;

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

// The newest complete weights from the WatchPolicy stream.
struct Mailbox {
  std::mutex mu;
  std::condition_variable cv;
  int64_t version = -1;
  std::string bytes;
  bool done = false;    // training_done received
  bool broken = false;  // the stream ended without training_done
  std::string why;
};

struct Pending {
  v1::TrajectoryChunk chunk;
  int sends = 0;
};

// kRefused: Register said INVALID_ARGUMENT, which retrying cannot change.
enum class SessionEnd { kTrainingDone, kStop, kBroken, kUnauthenticated, kRefused };

// The actor's Prometheus metrics (README "Monitoring"); updated once per
// chunk, per ack and per session.
struct ActorMetrics {
  explicit ActorMetrics(prometheus::Registry& r)
      : env_steps(AddCounter(r, "crowdrl_actor_env_steps_total", "Env steps stepped")),
        env_step_duration(AddHistogram(
            r, "crowdrl_actor_env_step_duration_seconds",
            "Wall time of one step of all K envs",
            {0.0001, 0.0002, 0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05})),
        inference_duration(AddHistogram(
            r, "crowdrl_actor_inference_duration_seconds",
            "Wall time of one batched policy inference for K envs",
            {0.0001, 0.0002, 0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05})),
        policy_version(AddGauge(r, "crowdrl_actor_policy_version",
                                "Version of the weights acting")),
        reconnects(AddCounter(r, "crowdrl_actor_reconnects_total",
                              "Sessions after the first (re-registrations)")),
        chunks_sent(AddCounter(r, "crowdrl_actor_chunks_sent_total", "Chunks sent the first time")),
        chunks_resent(AddCounter(r, "crowdrl_actor_chunks_resent_total",
                                 "Chunks sent again after a reconnect")),
        chunks_accepted(AddCounter(r, "crowdrl_actor_chunks_accepted_total",
                                   "Chunks the learner used for training")),
        chunks_lost_family(prometheus::BuildCounter()
                               .Name("crowdrl_actor_chunks_lost_total")
                               .Help("Chunks refused or undeliverable, by reason")
                               .Register(r)),
        risk_mean(AddGauge(r, "crowdrl_actor_risk_mean",
                           "Mean risk field C(sigma) per env step over the last chunk")) {
    auto& episodes_family = prometheus::BuildCounter()
                                .Name("crowdrl_actor_episodes_total")
                                .Help("Finished episodes, by outcome")
                                .Register(r);
    for (const char* outcome : {"reach_goal", "collision", "timeout"}) {
      episodes[outcome] = &episodes_family.Add({{"outcome", outcome}});
    }
    auto& terms = prometheus::BuildGauge()
                      .Name("crowdrl_actor_reward_by_term")
                      .Help("Running sum of each reward term over all env steps (reward units)")
                      .Register(r);
    for (const char* term : {"goal", "collision", "timeout", "disc", "pred", "pot"}) {
      reward_terms[term] = &terms.Add({{"term", term}});
    }
    // Exported at 0 from the start, so rates and alerts see every reason:
    // the learner's refusals and the actor's own.
    for (const char* reason : kChunkRefusalReasons) Lost(reason);
    for (const char* reason : {"undeliverable", "unacknowledged_at_exit", "refused"}) {
      Lost(reason);
    }
  }
  prometheus::Counter& Lost(const std::string& reason) {
    auto it = chunks_lost.find(reason);
    if (it == chunks_lost.end()) {
      it = chunks_lost.emplace(reason, &chunks_lost_family.Add({{"reason", reason}})).first;
    }
    return *it->second;
  }

  prometheus::Counter& env_steps;
  prometheus::Histogram& env_step_duration;
  prometheus::Histogram& inference_duration;
  prometheus::Gauge& policy_version;
  prometheus::Counter& reconnects;
  prometheus::Counter& chunks_sent;
  prometheus::Counter& chunks_resent;
  prometheus::Counter& chunks_accepted;
  prometheus::Family<prometheus::Counter>& chunks_lost_family;
  std::map<std::string, prometheus::Counter*> chunks_lost;  // guarded by Impl::mu_
  prometheus::Gauge& risk_mean;
  std::map<std::string, prometheus::Counter*> episodes;
  std::map<std::string, prometheus::Gauge*> reward_terms;
};

const char* OutcomeLabel(v1::EpisodeOutcome::Kind kind) {
  switch (kind) {
    case v1::EpisodeOutcome::KIND_REACH_GOAL:
      return "reach_goal";
    case v1::EpisodeOutcome::KIND_COLLISION:
      return "collision";
    default:
      return "timeout";
  }
}

}  // namespace

class Actor::Impl {
 public:
  explicit Impl(ActorOptions options) : options_(std::move(options)) {
    if (options_.actor_id.empty()) options_.actor_id = GenerateActorId();
  }

  absl::Status Run();
  ActorStats stats() const {
    std::lock_guard<std::mutex> lock(mu_);
    return stats_;
  }

 private:
  SessionEnd RunSession(std::string* why);
  absl::Status SetUpLease(const v1::Lease& lease);
  void ReadAcks(grpc::ClientReaderWriter<v1::TrajectoryChunk, v1::ChunkAck>* stream);
  void WatchWeights(v1::Learner::Stub* stub, grpc::ClientContext* context, int slot);
  // Writes one chunk when a credit is free; false when the stream broke.
  bool Send(grpc::ClientReaderWriter<v1::TrajectoryChunk, v1::ChunkAck>* stream,
            const v1::TrajectoryChunk& chunk, double timeout_s);
  // Needs mu_.
  void CountLost(const std::string& reason) {
    stats_.chunks_lost += 1;
    stats_.lost_by_reason[reason] += 1;
    if (metrics_ != nullptr) metrics_->Lost(reason).Increment();
  }
  bool ShouldStop() const {
    return StopRequested() ||
           (options_.max_seconds > 0 && SecondsSince(start_) > options_.max_seconds);
  }
  absl::Status WriteSummary() const;

  ActorOptions options_;
  ClientSecurity security_;  // loaded by Run()
  Clock::time_point start_;
  v1::RunConfig config_;
  v1::Lease lease_;

  // Envs, network and collector of the current lease (main thread only).
  std::unique_ptr<env::EnvBatch> envs_;
  std::unique_ptr<policy::RolloutCollector> collector_;
  policy::ActorCritic net_{nullptr};
  int64_t net_version_ = -1;
  int64_t next_sequence_ = 0;

  // Shared with the ack reader (mu_).
  mutable std::mutex mu_;
  std::condition_variable acked_;
  std::deque<Pending> unacked_;  // oldest first
  int in_flight_ = 0;            // sent in this session, not yet acknowledged
  int credits_ = 1;
  bool stream_broken_ = false;
  bool progressed_ = false;  // an accepted ack in this session
  // Sync: the sequence of the last chunk whose ack asked for another one.
  std::atomic<int64_t> more_wanted_sequence_{-1};
  ActorStats stats_;

  Mailbox mailbox_;
  std::unique_ptr<MetricsServer> metrics_server_;
  std::unique_ptr<ActorMetrics> metrics_;

 public:
  absl::StatusOr<std::string> StartMetrics() {
    if (metrics_server_ == nullptr && !options_.metrics_address.empty()) {
      CROWDRL_ASSIGN_OR_RETURN(metrics_server_, MetricsServer::Start(options_.metrics_address));
      metrics_ = std::make_unique<ActorMetrics>(metrics_server_->registry());
    }
    return metrics_server_ != nullptr ? metrics_server_->address() : std::string();
  }
};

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

void Actor::Impl::WatchWeights(v1::Learner::Stub* stub, grpc::ClientContext* context,
                               int slot) {
  v1::WatchPolicyRequest request;
  request.set_actor_slot(slot);
  request.set_have_version(-1);
  std::unique_ptr<grpc::ClientReader<v1::PolicyWeights>> reader =
      stub->WatchPolicy(context, request);
  v1::PolicyWeights message;
  std::string assembling;
  int64_t version = -1;
  int next_part = 0;
  int num_parts = 0;
  std::string protocol_error;
  while (reader->Read(&message)) {
    if (message.training_done()) {
      std::lock_guard<std::mutex> lock(mailbox_.mu);
      mailbox_.done = true;
      mailbox_.cv.notify_all();
      continue;
    }
    if (message.part() == 0) {
      assembling.clear();
      version = message.policy_version();
      next_part = 0;
    }
    if (message.part() == 0) num_parts = message.num_parts();
    if (message.policy_version() != version || message.part() != next_part ||
        message.num_parts() != num_parts || num_parts < 1 ||
        static_cast<size_t>(num_parts) > kMaxWeightsBytes / kWeightsPartBytes ||
        message.data().size() > kWeightsPartBytes) {
      protocol_error = absl::StrCat(
          "weights part ", message.part(), " of ", message.num_parts(), " (", message.data().size(),
          " bytes) of version ", message.policy_version(),
          " out of order, inconsistent or beyond the limits (parts of <= ", kWeightsPartBytes,
          " bytes, <= ", kMaxWeightsBytes, " bytes in all)");
      context->TryCancel();
      break;
    }
    assembling += message.data();
    ++next_part;
    if (next_part == message.num_parts()) {
      std::lock_guard<std::mutex> lock(mailbox_.mu);
      mailbox_.version = version;
      mailbox_.bytes.swap(assembling);
      mailbox_.cv.notify_all();
    }
  }
  const grpc::Status status = reader->Finish();
  std::lock_guard<std::mutex> lock(mailbox_.mu);
  if (!mailbox_.done) {
    mailbox_.broken = true;
    mailbox_.why = !protocol_error.empty()
                       ? protocol_error
                       : absl::StrCat("WatchPolicy ended: ", status.error_message(), " (code ",
                                      static_cast<int>(status.error_code()), ")");
  }
  mailbox_.cv.notify_all();
}

void Actor::Impl::ReadAcks(grpc::ClientReaderWriter<v1::TrajectoryChunk, v1::ChunkAck>* stream) {
  v1::ChunkAck ack;
  while (stream->Read(&ack)) {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto it = unacked_.begin(); it != unacked_.end(); ++it) {
      if (it->chunk.sequence() != ack.sequence()) continue;
      unacked_.erase(it);
      in_flight_ = std::max(0, in_flight_ - 1);
      break;
    }
    credits_ = std::max(1, ack.credits());
    if (ack.send_more()) {
      more_wanted_sequence_ = ack.sequence();
      std::lock_guard<std::mutex> mailbox_lock(mailbox_.mu);
      mailbox_.cv.notify_all();
    }
    if (ack.accepted()) {
      stats_.chunks_accepted += 1;
      if (metrics_ != nullptr) metrics_->chunks_accepted.Increment();
      stats_.accepted_env_steps += ack.env_steps();
      progressed_ = true;
    } else if (ack.code() == static_cast<int>(grpc::StatusCode::ALREADY_EXISTS)) {
      stats_.chunks_duplicate += 1;
    } else {
      CountLost(ack.reason().empty() ? std::string("refused") : ack.reason());
    }
    acked_.notify_all();
  }
  std::lock_guard<std::mutex> lock(mu_);
  stream_broken_ = true;
  acked_.notify_all();
}

bool Actor::Impl::Send(grpc::ClientReaderWriter<v1::TrajectoryChunk, v1::ChunkAck>* stream,
                       const v1::TrajectoryChunk& chunk, double timeout_s) {
  {
    std::unique_lock<std::mutex> lock(mu_);
    const bool ready = acked_.wait_for(
        lock, std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000)),
        [this] { return stream_broken_ || in_flight_ < credits_ || StopRequested(); });
    if (!ready || stream_broken_) return false;
    in_flight_ += 1;
  }
  return stream->Write(chunk);
}

SessionEnd Actor::Impl::RunSession(std::string* why) {
  v1::RunConfig defaults;
  {
    absl::StatusOr<v1::RunConfig> loaded = LoadRunConfig("", {});
    if (loaded.ok()) defaults = *loaded;
  }
  const double rpc_timeout =
      config_.has_distributed() ? config_.distributed().rpc_timeout_s()
                                : defaults.distributed().rpc_timeout_s();
  const int64_t limit = config_.has_distributed() ? config_.distributed().max_message_bytes()
                                                  : defaults.distributed().max_message_bytes();
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(static_cast<int>(limit));
  args.SetMaxSendMessageSize(static_cast<int>(limit));
  args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, kKeepaliveTimeMs);
  args.SetInt(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, kKeepaliveTimeoutMs);
  args.SetInt(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  security_.Apply(&args);
  std::shared_ptr<grpc::Channel> channel =
      grpc::CreateCustomChannel(options_.learner_address, security_.credentials, args);
  std::unique_ptr<v1::Learner::Stub> stub = v1::Learner::NewStub(channel);

  {
    std::lock_guard<std::mutex> lock(mu_);
    progressed_ = false;  // the backoff grows until a session makes progress
  }
  // Register.
  v1::Lease lease;
  {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() +
                         std::chrono::milliseconds(static_cast<int64_t>(rpc_timeout * 1000)));
    v1::RegisterRequest request;
    request.set_actor_id(options_.actor_id);
    request.set_incarnation(stats_.sessions);
    request.set_num_envs(options_.num_envs);
    security_.Apply(&context);
    const grpc::Status status = stub->Register(&context, request, &lease);
    if (status.error_code() == grpc::StatusCode::FAILED_PRECONDITION) {
      *why = status.error_message();
      return SessionEnd::kTrainingDone;
    }
    if (status.error_code() == grpc::StatusCode::UNAUTHENTICATED) {
      *why = absl::StrCat("the learner refused this actor's credentials: ",
                          status.error_message());
      return SessionEnd::kUnauthenticated;
    }
    if (status.error_code() == grpc::StatusCode::INVALID_ARGUMENT) {
      *why = absl::StrCat("the learner refused the registration: ", status.error_message());
      return SessionEnd::kRefused;
    }
    if (!status.ok()) {
      *why = absl::StrCat("Register failed: ", status.error_message(), " (code ",
                          static_cast<int>(status.error_code()), ")");
      return SessionEnd::kBroken;
    }
  }
  const absl::Status lease_ok = SetUpLease(lease);
  if (!lease_ok.ok()) {
    *why = absl::StrCat("unusable lease: ", lease_ok.message());
    return SessionEnd::kBroken;
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    stats_.sessions += 1;
    if (stats_.sessions > 1) {
      stats_.reconnects += 1;
      if (metrics_ != nullptr) metrics_->reconnects.Increment();
    }
    in_flight_ = 0;
    credits_ = config_.distributed().credits();
    stream_broken_ = false;
  }
  {
    std::lock_guard<std::mutex> lock(mailbox_.mu);
    mailbox_.version = -1;
    mailbox_.bytes.clear();
    mailbox_.done = mailbox_.broken = false;
  }
  Log(options_.actor_id,
      absl::StrFormat("registered: slot %d, seed stream %u, %d envs, learner at version %d, %s mode",
                      lease.actor_slot(), lease.seed_stream(), lease.num_envs(),
                      lease.policy_version(), config_.distributed().mode()));

  grpc::ClientContext watch_context;
  security_.Apply(&watch_context);
  std::thread watcher([&] { WatchWeights(stub.get(), &watch_context, lease.actor_slot()); });
  grpc::ClientContext stream_context;
  security_.Apply(&stream_context);
  stream_context.AddMetadata(kLeaseMetadataKey, absl::StrCat(lease.lease_id()));
  std::unique_ptr<grpc::ClientReaderWriter<v1::TrajectoryChunk, v1::ChunkAck>> stream =
      stub->StreamTrajectories(&stream_context);
  std::thread ack_reader([&] { ReadAcks(stream.get()); });

  SessionEnd end = SessionEnd::kBroken;
  const bool sync = config_.distributed().mode() == "sync";
  const int64_t steps = config_.ppo().num_steps();
  bool broken = false;

  // Chunks from earlier sessions go first, relabelled with this lease.
  std::vector<v1::TrajectoryChunk> resend;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto it = unacked_.begin(); it != unacked_.end();) {
      if (it->sends > kMaxResends) {
        CountLost("undeliverable");
        it = unacked_.erase(it);
        continue;
      }
      it->chunk.set_lease_id(lease.lease_id());
      it->chunk.set_actor_slot(lease.actor_slot());
      it->sends += 1;
      resend.push_back(it->chunk);
      ++it;
    }
    stats_.chunks_resent += static_cast<int64_t>(resend.size());
    if (metrics_ != nullptr) metrics_->chunks_resent.Increment(static_cast<double>(resend.size()));
  }
  for (const v1::TrajectoryChunk& c : resend) {
    if (!Send(stream.get(), c, rpc_timeout)) {
      broken = true;
      *why = "the trajectory stream broke while re-sending";
      break;
    }
  }

  int64_t last_sent_version = -1;
  int64_t last_sent_sequence = -1;
  while (!broken) {
    if (ShouldStop()) {
      end = SessionEnd::kStop;
      break;
    }
    // Wait for weights: any version at first; in sync mode a version newer
    // than the one that produced the last chunk.
    std::string bytes;
    int64_t version = -1;
    {
      std::unique_lock<std::mutex> lock(mailbox_.mu);
      const auto have_work = [&] {
        return mailbox_.done || mailbox_.broken ||
               (mailbox_.version >= 0 &&
                (!sync || mailbox_.version > last_sent_version ||
                 (last_sent_sequence >= 0 && more_wanted_sequence_ == last_sent_sequence)));
      };
      const Clock::time_point wait_start = Clock::now();
      while (!have_work() && SecondsSince(wait_start) < rpc_timeout && !ShouldStop()) {
        mailbox_.cv.wait_for(lock, std::chrono::milliseconds(100));
      }
      if (mailbox_.done) {
        end = SessionEnd::kTrainingDone;
        *why = "the learner finished the run";
        break;
      }
      if (mailbox_.broken) {
        *why = mailbox_.why;
        break;
      }
      if (ShouldStop()) continue;
      if (!have_work()) {
        *why = absl::StrFormat("no new policy version within %.0f s", rpc_timeout);
        break;
      }
      if (mailbox_.version > net_version_) {
        version = mailbox_.version;
        bytes.swap(mailbox_.bytes);
      }
    }
    if (version >= 0) {
      const absl::Status loaded = policy::DeserializeWeights(bytes, net_);
      if (!loaded.ok()) {
        *why = absl::StrCat("weights of version ", version, ": ", loaded.message());
        break;
      }
      net_version_ = version;
      if (metrics_ != nullptr) metrics_->policy_version.Set(static_cast<double>(version));
      std::lock_guard<std::mutex> lock(mu_);
      stats_.weight_updates += 1;
      stats_.last_version = version;
    }
    policy::RolloutInfo info;
    const policy::RolloutBatch batch = collector_->Collect(net_, steps, &info);
    v1::TrajectoryChunk chunk = policy::EncodeChunk(batch, info);
    chunk.set_actor_slot(lease.actor_slot());
    chunk.set_lease_id(lease.lease_id());
    chunk.set_sequence(next_sequence_++);
    chunk.set_policy_version(net_version_);
    if (metrics_ != nullptr) {
      ActorMetrics& m = *metrics_;
      m.env_steps.Increment(static_cast<double>(batch.steps() * batch.envs()));
      for (double s : info.env_step_seconds) m.env_step_duration.Observe(s);
      for (double s : info.inference_call_seconds) m.inference_duration.Observe(s);
      for (const v1::EpisodeOutcome& e : chunk.episodes()) {
        m.episodes[OutcomeLabel(e.kind())]->Increment();
      }
      const env::RewardTerms& t = info.term_sums;
      m.reward_terms["goal"]->Increment(t.goal);
      m.reward_terms["collision"]->Increment(t.collision);
      m.reward_terms["timeout"]->Increment(t.timeout);
      m.reward_terms["disc"]->Increment(t.disc);
      m.reward_terms["pred"]->Increment(t.pred);
      m.reward_terms["pot"]->Increment(t.pot);
      m.risk_mean.Set(info.risk_sum / static_cast<double>(batch.steps() * batch.envs()));
      m.chunks_sent.Increment();
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      stats_.env_steps += batch.steps() * batch.envs();
      stats_.episodes += static_cast<int64_t>(info.finished.size());
      stats_.chunks_sent += 1;
      unacked_.push_back(Pending{chunk, 1});
    }
    if (!Send(stream.get(), chunk, rpc_timeout)) {
      *why = "the trajectory stream broke";
      break;
    }
    last_sent_version = net_version_;
    last_sent_sequence = chunk.sequence();
  }

  // Tear down: a finished run closes the stream politely (its last acks
  // still arrive); anything else cancels.
  if (end == SessionEnd::kTrainingDone || end == SessionEnd::kStop) {
    stream->WritesDone();
    std::unique_lock<std::mutex> lock(mu_);
    acked_.wait_for(lock, std::chrono::seconds(2),
                    [this] { return in_flight_ == 0 || stream_broken_; });
  }
  stream_context.TryCancel();
  ack_reader.join();
  stream->Finish();
  watch_context.TryCancel();
  watcher.join();
  return end;
}

absl::Status Actor::Impl::Run() {
  start_ = Clock::now();
  if (options_.learner_address.empty()) {
    return absl::InvalidArgumentError("--learner must be HOST:PORT of the learner");
  }
  CROWDRL_ASSIGN_OR_RETURN(security_, LoadClientSecurity(options_.security));
  torch::set_num_threads(1);
  InstallStopSignalHandlers();
  CROWDRL_ASSIGN_OR_RETURN(const std::string metrics_address, StartMetrics());
  if (!metrics_address.empty()) {
    Log(options_.actor_id, absl::StrCat("metrics on http://", metrics_address, "/metrics"));
  }
  v1::RunConfig defaults;
  CROWDRL_ASSIGN_OR_RETURN(defaults, LoadRunConfig("", {}));
  std::mt19937_64 jitter_rng(std::random_device{}());
  int failures = 0;
  while (true) {
    std::string why;
    const SessionEnd end = RunSession(&why);
    if (end == SessionEnd::kTrainingDone) {
      std::lock_guard<std::mutex> lock(mu_);
      stats_.training_done = true;
      Log(options_.actor_id, why);
      break;
    }
    if (end == SessionEnd::kUnauthenticated) {
      Log(options_.actor_id, why);
      WriteSummary().IgnoreError();
      return absl::UnauthenticatedError(why);
    }
    if (end == SessionEnd::kRefused) {
      Log(options_.actor_id, why);
      WriteSummary().IgnoreError();
      return absl::InvalidArgumentError(why);
    }
    if (end == SessionEnd::kStop || ShouldStop()) break;
    bool progressed;
    {
      std::lock_guard<std::mutex> lock(mu_);
      progressed = progressed_;
    }
    failures = progressed ? 1 : failures + 1;
    const v1::DistributedConfig& d =
        config_.has_distributed() ? config_.distributed() : defaults.distributed();
    const double base =
        std::min(d.reconnect_max_s(), d.reconnect_initial_s() * std::pow(2.0, failures - 1));
    const double delay = base * std::uniform_real_distribution<double>(0.5, 1.0)(jitter_rng);
    Log(options_.actor_id, absl::StrFormat("%s; reconnecting in %.2f s", why, delay));
    const Clock::time_point wait_start = Clock::now();
    while (SecondsSince(wait_start) < delay && !ShouldStop()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (ShouldStop()) break;
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const Pending& p : unacked_) {
      (void)p;
      CountLost("unacknowledged_at_exit");
    }
    unacked_.clear();
  }
  const ActorStats s = stats();
  Log(options_.actor_id,
      absl::StrFormat("done: %d env steps, %d chunks sent (%d accepted, %d re-sent, %d lost), "
                      "%d reconnects, last version %d",
                      s.env_steps, s.chunks_sent, s.chunks_accepted, s.chunks_resent,
                      s.chunks_lost, s.reconnects, s.last_version));
  return WriteSummary();
}

absl::Status Actor::Impl::WriteSummary() const {
  if (options_.summary_path.empty()) return absl::OkStatus();
  const ActorStats s = stats();
  JsonWriter json;
  json.BeginObject()
      .Field("actor_id", options_.actor_id)
      .Key("env_steps").Int(s.env_steps)
      .Key("episodes").Int(s.episodes)
      .Key("chunks_sent").Int(s.chunks_sent)
      .Key("chunks_resent").Int(s.chunks_resent)
      .Key("chunks_accepted").Int(s.chunks_accepted)
      .Key("accepted_env_steps").Int(s.accepted_env_steps)
      .Key("chunks_duplicate").Int(s.chunks_duplicate)
      .Key("chunks_lost").Int(s.chunks_lost)
      .Key("sessions").Int(s.sessions)
      .Key("reconnects").Int(s.reconnects)
      .Key("weight_updates").Int(s.weight_updates)
      .Key("last_version").Int(s.last_version)
      .Field("training_done", s.training_done)
      .Key("lost_by_reason").BeginObject();
  for (const auto& [reason, count] : s.lost_by_reason) json.Key(reason).Int(count);
  json.EndObject().EndObject();
  return WriteFileAtomically(options_.summary_path, json.str() + "\n");
}

Actor::Actor(ActorOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
Actor::~Actor() = default;
absl::Status Actor::Run() { return impl_->Run(); }
ActorStats Actor::stats() const { return impl_->stats(); }
absl::StatusOr<std::string> Actor::StartMetrics() { return impl_->StartMetrics(); }

}  // namespace crowdrl::actor
