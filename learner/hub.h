// LearnerHub: the state the gRPC handlers and the learner loop share. The
// handlers register actors (leases), validate and queue chunks, and stream
// weights to watchers; the learner loop pops chunks, acknowledges them and
// publishes new versions. Thread-safe; no LibTorch (the learner loop is the
// only thread that touches it).
//
// Lock order: the hub's mutex may be held while a watcher's or an ack sink's
// own mutex is taken, never the other way round.
#ifndef CROWDRL_LEARNER_HUB_H_
#define CROWDRL_LEARNER_HUB_H_

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "common/mutex.h"
#include "common/protocol.h"
#include "crowdrl/v1/config.pb.h"
#include "crowdrl/v1/learner.pb.h"
#include "learner/chunk_validation.h"
#include "learner/learner_metrics.h"

namespace crowdrl::learner {

// How far past the highest sequence queued from an actor its next chunk may
// be: the credits it may have in flight plus a margin for chunks it gave up
// on. A larger jump is refused "sequence_jump" (it would lock the actor's
// later chunks out as duplicates).
inline constexpr int64_t kSequenceJumpMargin = 1024;
// Acks one trajectory stream may have waiting to be written. A client that
// does not read its acks reaches it; the learner then stops reading that
// stream (memory per stream stays bounded) and counts it "unread_acks".
inline constexpr size_t kMaxPendingAcks = 256;
// Open WatchPolicy calls at most (one per actor is what a run needs); more
// are refused RESOURCE_EXHAUSTED and counted "too_many_watchers".
inline constexpr size_t kMaxWatchers = 256;
// Leases live at once (Register beyond it: RESOURCE_EXHAUSTED too_many_leases),
// and of them the ones still waiting for their stream: a Register past that
// releases the oldest waiting lease. Together with seed streams returning to
// a pool when their lease ends before any chunk was taken from it, a flood of
// Registers cannot use up the run's env::kSeedStreams.
inline constexpr size_t kMaxLiveLeases = 512;
inline constexpr size_t kMaxWaitingLeases = 64;

// Where the acknowledgements of one trajectory stream go. Send() after the
// stream has ended is a no-op.
class AckSink {
 public:
  virtual ~AckSink() = default;
  virtual void Send(const v1::ChunkAck& ack) = 0;
};

// One version of the weights, serialized (policy/weights.h).
struct PublishedWeights {
  int64_t version = 0;
  std::string bytes;
};

// A WatchPolicy stream. Offer() hands it the newest weights (it sends them
// when it is idle, skipping versions it had no time for); OfferDone() says the
// run finished: after the pending weights it sends training_done and ends.
class WeightsWatcher {
 public:
  virtual ~WeightsWatcher() = default;
  virtual void Offer(std::shared_ptr<const PublishedWeights> weights) = 0;
  virtual void OfferDone() = 0;
};

struct QueuedChunk {
  v1::TrajectoryChunk chunk;
  std::shared_ptr<AckSink> sink;
  std::string actor_id;
  int64_t bytes = 0;
};

struct HubCounters {
  int64_t leases_granted = 0;
  int64_t chunks_received = 0;      // every chunk read from a stream
  int64_t bytes_received = 0;       // their serialized size
  int64_t chunks_rejected = 0;      // refused at the door (see rejected_by_reason)
  std::map<std::string, int64_t> rejected_by_reason;
  // Calls refused UNAUTHENTICATED, by reason (common/security.h).
  std::map<std::string, int64_t> unauthenticated_by_reason;
  // Streams the learner stopped serving or refused, by reason ("unread_acks":
  // the client let more than kMaxPendingAcks acks pile up; "too_many_watchers").
  std::map<std::string, int64_t> streams_cut_by_reason;
  int open_streams = 0;             // trajectory streams now connected
  int bound_streams = 0;            // of them, the ones holding a live lease (actors)
  int live_leases = 0;
  int64_t leases_expired = 0;       // released because no stream took them in time
  int64_t leases_evicted = 0;       // released unstreamed: kMaxWaitingLeases others waited
  int64_t registers_refused = 0;    // Register calls refused (bad request, too many leases)
  int64_t seed_streams_reused = 0;  // leases given a seed stream no chunk was taken from
};

struct HubOptions {
  v1::RunConfig config;        // sent with every lease
  int64_t obs_dim = 0;         // D
  int64_t gru_hidden = 0;      // G
  // The most envs a lease may have: env::kMaxEnvsPerActor, the bound of the
  // seed layout, passed in by the learner (this target does not see env/).
  int max_envs_per_actor = 0;
  int64_t initial_version = 0;
  uint64_t leases_issued = 0;  // seed streams already used in this run dir
  // Called (under the hub's lock) with the new leases_issued count before a
  // lease is returned, so a restarted learner never reuses a seed stream.
  std::function<absl::Status(uint64_t)> persist_leases;
  // Where the hub counts its events for Prometheus as they happen (chunks
  // read, refused at the door, calls unauthenticated); null: no metrics.
  LearnerMetrics* metrics = nullptr;
};

class LearnerHub {
 public:
  explicit LearnerHub(HubOptions options);

  // --- gRPC side -----------------------------------------------------------
  // A new lease: the lowest free slot, a seed stream (one returned unused by
  // an ended lease, else the next new one), and a lease id
  // drawn from the OS's random source (unguessable: the id is what lets a
  // stream speak for the lease); a previous lease of the same actor_id is
  // revoked. FAILED_PRECONDITION once training is done, INVALID_ARGUMENT for
  // a bad request.
  absl::StatusOr<v1::Lease> Register(const v1::RegisterRequest& request);
  // A trajectory stream opened, naming `lease_id` in its metadata (0: none).
  // Returns the stream's id. A live lease not yet held by a stream is bound
  // to this one; a lease and a stream are bound one to one, for good.
  uint64_t StreamOpened(uint64_t lease_id);
  // The stream ended: the lease bound to it (if any) is released and its
  // slot becomes free. A stream never releases a lease it does not hold.
  void StreamClosed(uint64_t stream_id);
  // Validates the chunk arriving on stream `stream_id` (lease and its stream,
  // slot, version, sequence, tensors). OK: queued for the learner loop, which
  // acknowledges it. Otherwise the status to acknowledge with at once
  // (INVALID_ARGUMENT malformed, unknown lease, a lease of another stream or
  // a sequence jump; ALREADY_EXISTS duplicate sequence; RESOURCE_EXHAUSTED
  // queue full; FAILED_PRECONDITION training done); the reason is counted.
  absl::Status Submit(v1::TrajectoryChunk chunk, int64_t bytes, std::shared_ptr<AckSink> sink,
                      uint64_t stream_id);
  // Bytes on a trajectory stream that are no TrajectoryChunk: counted as
  // received and rejected ("undecodable"); returns the status to ack with.
  absl::Status RefuseUndecodable(int64_t bytes);
  // A call refused for its credentials (counted only).
  void CountUnauthenticated(const std::string& reason);
  // A stream the learner stopped reading and acknowledging (counted only).
  void CountStreamCut(const std::string& reason);
  void AddWatcher(WeightsWatcher* watcher);
  size_t watcher_count() const;
  void RemoveWatcher(WeightsWatcher* watcher);

  // --- learner-loop side ---------------------------------------------------
  // Waits up to `timeout` for a chunk.
  bool Pop(QueuedChunk* out, std::chrono::milliseconds timeout);
  // Everything still queued (to acknowledge at shutdown).
  std::deque<QueuedChunk> Drain();
  // Makes `version` current and offers it to every watcher.
  void Publish(int64_t version, std::string bytes);
  // Training finished: watchers get training_done, Register is refused,
  // further chunks are refused with FAILED_PRECONDITION.
  void FinishTraining();

  // Releases every lease no stream has taken within `max_age` of its grant
  // (an actor that registered and went quiet); returns how many.
  int ExpireUnstreamedLeases(std::chrono::steady_clock::duration max_age);
  // K of every live lease held by a stream, by lease id (a lease whose
  // actor never opened its stream sends nothing and is left out).
  std::map<uint64_t, int> StreamingLeaseEnvs() const;
  int64_t version() const;
  size_t queue_depth() const;
  HubCounters counters() const;
  const HubOptions& options() const { return options_; }

 private:
  struct Lease {
    std::string actor_id;
    int slot = 0;
    int num_envs = 0;
    uint64_t stream = 0;  // the stream holding it; 0 until one does
    std::chrono::steady_clock::time_point granted;
    uint32_t seed_stream = 0;
    bool trained_on = false;  // a chunk of it was queued for the learner
  };
  // Counts a refused chunk by its reason and returns the Refusal() status.
  absl::Status Reject(absl::StatusCode code, ChunkRefusal refusal, absl::string_view detail)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // One chunk of `bytes` read.
  void CountReceived(int64_t bytes) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::StatusOr<v1::Lease> GrantLease(const v1::RegisterRequest& request)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // Releases the oldest leases still waiting for a stream until at most
  // `keep` wait.
  void EvictWaitingLeases(size_t keep) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  void ReleaseLease(std::map<uint64_t, Lease>::iterator it) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // Binds the lease to the stream if neither is bound yet; true if they are
  // bound to each other afterwards.
  bool Bind(uint64_t lease_id, Lease& lease, uint64_t stream_id)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  const HubOptions options_;
  mutable Mutex mu_;  // Pop waits on it for queue_
  std::deque<QueuedChunk> queue_ ABSL_GUARDED_BY(mu_);
  std::map<uint64_t, Lease> leases_ ABSL_GUARDED_BY(mu_);  // live leases by id
  // actor_id -> live lease id
  std::map<std::string, uint64_t> lease_of_actor_ ABSL_GUARDED_BY(mu_);
  // actor_id -> highest sequence queued from the stream holding its lease
  // (kept across its leases, so that a re-sent chunk is recognised).
  std::map<std::string, int64_t> last_sequence_ ABSL_GUARDED_BY(mu_);
  // stream id -> the lease it holds
  std::map<uint64_t, uint64_t> lease_of_stream_ ABSL_GUARDED_BY(mu_);
  uint64_t next_stream_id_ ABSL_GUARDED_BY(mu_) = 0;
  std::set<int> used_slots_ ABSL_GUARDED_BY(mu_);
  // Seed streams of leases that ended before any of their chunks was queued:
  // nothing trained on their episodes, so the next lease may take them.
  std::set<uint32_t> unused_seed_streams_ ABSL_GUARDED_BY(mu_);
  std::set<WeightsWatcher*> watchers_ ABSL_GUARDED_BY(mu_);
  std::shared_ptr<const PublishedWeights> current_ ABSL_GUARDED_BY(mu_);
  int64_t version_ ABSL_GUARDED_BY(mu_);
  uint64_t leases_issued_ ABSL_GUARDED_BY(mu_);
  bool done_ ABSL_GUARDED_BY(mu_) = false;
  HubCounters counters_ ABSL_GUARDED_BY(mu_);
};

}  // namespace crowdrl::learner

#endif  // CROWDRL_LEARNER_HUB_H_
