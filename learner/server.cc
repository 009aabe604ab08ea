#include "learner/server.h"

#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/impl/codegen/proto_utils.h>
#include <grpcpp/support/byte_buffer.h>

#include <algorithm>
#include <chrono>
#include <deque>

#include "absl/base/thread_annotations.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "common/mutex.h"
#include "common/security.h"
#include "crowdrl/v1/learner.grpc.pb.h"
#include "learner/chunk_validation.h"
#include "learner/policy_stream.h"

namespace crowdrl::learner {
namespace {

constexpr char kServiceName[] = "crowdrl.v1.Learner";

grpc::Status ToGrpc(const absl::Status& s) {
  return grpc::Status(static_cast<grpc::StatusCode>(s.code()), std::string(s.message()));
}

// StreamTrajectories is served raw (bytes in, bytes out) so that bytes that
// do not decode as a TrajectoryChunk are seen, refused and counted: a typed
// reactor would see them only as the end of the stream.
using RawBidiReactor = grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>;

class TrajectoryStream;

// The ack side of one trajectory stream: acks may be sent from any thread;
// one write is in flight at a time, the rest wait in order. The stream's
// Finish comes only when no write is in flight, so `stream_` is valid while
// `writing_` is set. The lock is taken and released by hand: calls into gRPC
// (StartWrite, Finish) are made after releasing it, and clang checks that
// every path releases it exactly once.
class AckChannel final : public AckSink {
 public:
  AckChannel(TrajectoryStream* stream, LearnerHub* hub) : stream_(stream), hub_(hub) {}
  void Send(const v1::ChunkAck& ack) override;
  void WriteDone(bool ok);
  void ReadsDone();
  void Cancelled();
  void Detach();
  // No more reads: the stream finished, or its client stopped reading acks.
  bool stop_reading() {
    MutexLock lock(&mu_);
    return finished_ || overflowed_;
  }

 private:
  // Called with mu_ held; releases it.
  void StartWriteOrFinish() ABSL_UNLOCK_FUNCTION(mu_);

  Mutex mu_;
  TrajectoryStream* stream_ ABSL_GUARDED_BY(mu_);
  LearnerHub* const hub_;
  std::deque<grpc::ByteBuffer> pending_ ABSL_GUARDED_BY(mu_);  // serialized acks
  // More than kMaxPendingAcks waited: no more acks or reads.
  bool overflowed_ ABSL_GUARDED_BY(mu_) = false;
  bool writing_ ABSL_GUARDED_BY(mu_) = false;
  bool reads_done_ ABSL_GUARDED_BY(mu_) = false;
  bool cancelled_ ABSL_GUARDED_BY(mu_) = false;
  bool failed_ ABSL_GUARDED_BY(mu_) = false;
  bool finished_ ABSL_GUARDED_BY(mu_) = false;
};

class TrajectoryStream final : public RawBidiReactor {
 public:
  TrajectoryStream(grpc::CallbackServerContext* context, LearnerHub* hub) : hub_(hub) {
    const auto& metadata = context->client_metadata();
    const auto it = metadata.find(kLeaseMetadataKey);
    uint64_t lease_id = 0;
    if (it != metadata.end() &&
        !absl::SimpleAtoi(absl::string_view(it->second.data(), it->second.size()), &lease_id)) {
      lease_id = 0;
    }
    channel_ = std::make_shared<AckChannel>(this, hub_);
    stream_id_ = hub_->StreamOpened(lease_id);
    StartRead(&incoming_);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {
      channel_->ReadsDone();
      return;
    }
    const int64_t bytes = static_cast<int64_t>(incoming_.Length());
    v1::TrajectoryChunk chunk;
    const bool decoded =
        grpc::SerializationTraits<v1::TrajectoryChunk>::Deserialize(&incoming_, &chunk).ok();
    incoming_.Clear();
    const int64_t sequence = decoded ? chunk.sequence() : -1;
    const absl::Status status = decoded
                                    ? hub_->Submit(std::move(chunk), bytes, channel_, stream_id_)
                                    : hub_->RefuseUndecodable(bytes);
    if (!status.ok()) {
      v1::ChunkAck ack;
      ack.set_sequence(sequence);
      ack.set_accepted(false);
      ack.set_code(static_cast<int>(status.code()));
      ack.set_reason(ReasonOf(status));
      ack.set_credits(hub_->options().config.distributed().credits());
      channel_->Send(ack);
    }
    if (!channel_->stop_reading()) StartRead(&incoming_);
  }
  void OnWriteDone(bool ok) override { channel_->WriteDone(ok); }
  void OnCancel() override { channel_->Cancelled(); }
  void OnDone() override {
    channel_->Detach();
    hub_->StreamClosed(stream_id_);
    delete this;
  }

 private:
  LearnerHub* hub_;
  uint64_t stream_id_ = 0;  // the hub's name for this stream
  std::shared_ptr<AckChannel> channel_;
  grpc::ByteBuffer incoming_;
};

void AckChannel::Send(const v1::ChunkAck& ack) {
  grpc::ByteBuffer serialized;
  bool own_buffer = false;
  if (!grpc::SerializationTraits<v1::ChunkAck>::Serialize(ack, &serialized, &own_buffer).ok()) {
    return;  // an ack of a few scalars always serializes
  }
  mu_.Lock();
  if (stream_ == nullptr || finished_ || failed_ || cancelled_ || overflowed_) {
    mu_.Unlock();
    return;
  }
  if (pending_.size() >= kMaxPendingAcks) {
    // The client is not reading its acks: drop the queue (the write in flight
    // stays until it completes) and read no more from this stream, so HTTP/2
    // flow control stops the client. The call ends when the client goes.
    overflowed_ = true;
    while (pending_.size() > (writing_ ? 1u : 0u)) pending_.pop_back();
    mu_.Unlock();
    hub_->CountStreamCut("unread_acks");
    return;
  }
  pending_.push_back(std::move(serialized));
  if (writing_) {
    mu_.Unlock();
    return;
  }
  StartWriteOrFinish();
}

void AckChannel::StartWriteOrFinish() {
  if (!pending_.empty() && !failed_ && !cancelled_) {
    writing_ = true;
    const grpc::ByteBuffer* next = &pending_.front();  // deque: stable while we push back
    TrajectoryStream* stream = stream_;
    mu_.Unlock();
    stream->StartWrite(next);
    return;
  }
  writing_ = false;
  if (!finished_ && (reads_done_ || cancelled_ || failed_)) {
    finished_ = true;
    TrajectoryStream* stream = stream_;
    const bool ok = reads_done_ && !cancelled_ && !failed_;
    mu_.Unlock();
    stream->Finish(ok ? grpc::Status::OK : grpc::Status::CANCELLED);
    return;
  }
  mu_.Unlock();
}

void AckChannel::WriteDone(bool ok) {
  mu_.Lock();
  pending_.pop_front();
  if (!ok) {
    failed_ = true;
    pending_.clear();
  }
  StartWriteOrFinish();
}

void AckChannel::ReadsDone() {
  mu_.Lock();
  reads_done_ = true;
  if (writing_) {
    mu_.Unlock();
    return;
  }
  StartWriteOrFinish();
}

void AckChannel::Cancelled() {
  mu_.Lock();
  cancelled_ = true;
  if (writing_) {
    mu_.Unlock();
    return;
  }
  StartWriteOrFinish();
}

void AckChannel::Detach() {
  MutexLock lock(&mu_);
  stream_ = nullptr;
  finished_ = true;
}

// A call refused before it started (UNAUTHENTICATED).
template <typename Reactor>
class RefusedCall final : public Reactor {
 public:
  explicit RefusedCall(const grpc::Status& status) { this->Finish(status); }
  void OnDone() override { delete this; }
};

}  // namespace

class LearnerServer::Service final
    : public v1::Learner::WithCallbackMethod_Register<
          v1::Learner::WithRawCallbackMethod_StreamTrajectories<
              v1::Learner::WithCallbackMethod_WatchPolicy<v1::Learner::Service>>> {
 public:
  Service(LearnerHub* hub, const ServerSecurity* security) : hub_(hub), security_(security) {}

  grpc::ServerUnaryReactor* Register(grpc::CallbackServerContext* context,
                                     const v1::RegisterRequest* request,
                                     v1::Lease* response) override {
    grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
    const absl::Status allowed = Check(*context);
    if (!allowed.ok()) {
      reactor->Finish(ToGrpc(allowed));
      return reactor;
    }
    absl::StatusOr<v1::Lease> lease = hub_->Register(*request);
    if (lease.ok()) {
      *response = *std::move(lease);
      reactor->Finish(grpc::Status::OK);
    } else {
      reactor->Finish(ToGrpc(lease.status()));
    }
    return reactor;
  }

  RawBidiReactor* StreamTrajectories(grpc::CallbackServerContext* context) override {
    const absl::Status allowed = Check(*context);
    if (!allowed.ok()) return new RefusedCall<RawBidiReactor>(ToGrpc(allowed));
    return new TrajectoryStream(context, hub_);
  }

  grpc::ServerWriteReactor<v1::PolicyWeights>* WatchPolicy(
      grpc::CallbackServerContext* context, const v1::WatchPolicyRequest* request) override {
    const absl::Status allowed = Check(*context);
    if (!allowed.ok()) {
      return new RefusedCall<grpc::ServerWriteReactor<v1::PolicyWeights>>(ToGrpc(allowed));
    }
    // Each watcher holds up to one part of the weights in flight: a cap on
    // their number bounds what clients that never read can pin.
    if (hub_->watcher_count() >= kMaxWatchers) {
      hub_->CountStreamCut("too_many_watchers");
      return new RefusedCall<grpc::ServerWriteReactor<v1::PolicyWeights>>(
          grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                       absl::StrCat("too_many_watchers: ", kMaxWatchers,
                                    " WatchPolicy calls are open already")));
    }
    return NewPolicyStream(hub_, request->have_version());
  }

 private:
  absl::Status Check(const grpc::CallbackServerContext& context) {
    if (security_ == nullptr) return absl::OkStatus();
    absl::Status status = CheckCall(*security_, context);
    if (!status.ok()) hub_->CountUnauthenticated(ReasonOf(status));
    return status;
  }

  LearnerHub* hub_;
  const ServerSecurity* security_;
};

absl::StatusOr<std::unique_ptr<LearnerServer>> LearnerServer::Start(
    const std::string& address, LearnerHub* hub, const ServerSecurity* security) {
  std::unique_ptr<LearnerServer> server(new LearnerServer());
  server->service_ = std::make_unique<Service>(hub, security);
  grpc::EnableDefaultHealthCheckService(true);
  grpc::ServerBuilder builder;
  const int64_t limit = hub->options().config.distributed().max_message_bytes();
  // No message from an actor is bigger than a chunk of the most envs a lease
  // may have (Register refuses K whose chunks would exceed the limit): read
  // nothing larger, so concurrent huge messages cannot inflate the learner.
  const ChunkSpec largest{hub->options().config.ppo().num_steps(),
                          hub->options().max_envs_per_actor,
                          hub->options().obs_dim, hub->options().gru_hidden};
  builder.SetMaxReceiveMessageSize(
      static_cast<int>(std::min<int64_t>(limit, MaxChunkBytes(largest))));
  builder.SetMaxSendMessageSize(static_cast<int>(limit));
  // Without BDP probing the receive window of a stream stays at its 64 KiB
  // default: a client that floods a stream the learner no longer reads (see
  // kMaxPendingAcks) pins that much, not the tens of MB an auto-grown window
  // would buffer. Loopback and LAN links still fill it many times per chunk.
  builder.AddChannelArgument(GRPC_ARG_HTTP2_BDP_PROBE, 0);
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS,
                             kKeepaliveTimeMs / 2);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  // gRPC turns SO_REUSEPORT on by default: a second learner on the same port
  // would then start and silently share the actors with the first.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.AddListeningPort(
      address, security != nullptr ? security->credentials : grpc::InsecureServerCredentials(),
      &server->port_);
  builder.RegisterService(server->service_.get());
  server->server_ = builder.BuildAndStart();
  if (server->server_ == nullptr || server->port_ == 0) {
    return absl::UnavailableError(absl::StrCat(
        "cannot listen on ", address, " (address in use, or not a HOST:PORT of this machine?)"));
  }
  grpc::HealthCheckServiceInterface* health = server->server_->GetHealthCheckService();
  if (health != nullptr) {
    health->SetServingStatus(true);
    health->SetServingStatus(kServiceName, true);
  }
  return server;
}

void LearnerServer::Shutdown(double grace_s) {
  if (server_ == nullptr) return;
  grpc::HealthCheckServiceInterface* health = server_->GetHealthCheckService();
  if (health != nullptr) health->Shutdown();
  server_->Shutdown(std::chrono::system_clock::now() +
                    std::chrono::milliseconds(static_cast<int64_t>(grace_s * 1000)));
  server_->Wait();
  server_.reset();
}

LearnerServer::~LearnerServer() { Shutdown(0.0); }

}  // namespace crowdrl::learner
