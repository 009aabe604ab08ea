#include "learner/hub.h"

#include <algorithm>
#include <iterator>
#include <random>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "common/protocol.h"

namespace crowdrl::learner {

LearnerHub::LearnerHub(HubOptions options)
    : options_(std::move(options)),
      version_(options_.initial_version),
      leases_issued_(options_.leases_issued) {}

absl::Status LearnerHub::Reject(absl::StatusCode code, ChunkRefusal refusal,
                                absl::string_view detail) {
  const std::string reason = ReasonName(refusal);
  counters_.chunks_rejected += 1;
  counters_.rejected_by_reason[reason] += 1;
  if (options_.metrics != nullptr) options_.metrics->OnChunksDropped(reason);
  return Refusal(code, refusal, detail);
}

absl::StatusOr<v1::Lease> LearnerHub::Register(const v1::RegisterRequest& request) {
  MutexLock lock(&mu_);
  absl::StatusOr<v1::Lease> lease = GrantLease(request);
  if (!lease.ok()) counters_.registers_refused += 1;
  return lease;
}

absl::StatusOr<v1::Lease> LearnerHub::GrantLease(const v1::RegisterRequest& request) {
  if (done_) {
    return Refusal(absl::StatusCode::kFailedPrecondition, ChunkRefusal::kTrainingDone,
                   "this run has finished");
  }
  if (request.actor_id().empty() || request.actor_id().size() > 256) {
    return absl::InvalidArgumentError("actor_id must have 1 to 256 characters");
  }
  const int num_envs =
      request.num_envs() > 0 ? request.num_envs() : options_.config.distributed().envs_per_actor();
  if (num_envs > options_.max_envs_per_actor || request.num_envs() < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "num_envs must be in [0, ", options_.max_envs_per_actor, "], got ", request.num_envs()));
  }
  const ChunkSpec spec{options_.config.ppo().num_steps(), num_envs, options_.obs_dim,
                       options_.gru_hidden};
  if (MaxChunkBytes(spec) > options_.config.distributed().max_message_bytes()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "num_envs ", num_envs, ": a chunk could reach ", MaxChunkBytes(spec),
        " bytes, more than distributed.max_message_bytes (",
        options_.config.distributed().max_message_bytes(), ")"));
  }
  // A re-registering actor gives up its previous lease.
  const auto previous = lease_of_actor_.find(request.actor_id());
  if (previous != lease_of_actor_.end()) {
    const auto it = leases_.find(previous->second);
    if (it != leases_.end()) ReleaseLease(it);
    lease_of_actor_.erase(request.actor_id());
  }
  if (leases_.size() >= kMaxLiveLeases) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "too_many_leases: ", leases_.size(), " leases are live (at most ", kMaxLiveLeases, ")"));
  }
  EvictWaitingLeases(kMaxWaitingLeases - 1);
  uint64_t stream = 0;
  if (!unused_seed_streams_.empty()) {
    stream = *unused_seed_streams_.begin();
    unused_seed_streams_.erase(unused_seed_streams_.begin());
    counters_.seed_streams_reused += 1;
  } else {
    stream = leases_issued_;
    if (options_.persist_leases) {
      const absl::Status persisted = options_.persist_leases(stream + 1);
      if (!persisted.ok()) {
        return absl::UnavailableError(
            absl::StrCat("the learner cannot record the lease: ", persisted.message()));
      }
    }
    leases_issued_ = stream + 1;
  }
  int slot = 0;
  while (used_slots_.count(slot) != 0) ++slot;
  used_slots_.insert(slot);
  // 64 bits from the OS (getrandom): a stream can only act for a lease whose
  // id it was told, and no id says anything about another.
  uint64_t lease_id = 0;
  {
    std::random_device random;
    while (lease_id == 0 || leases_.count(lease_id) != 0) {
      lease_id = (static_cast<uint64_t>(random()) << 32) ^ static_cast<uint64_t>(random());
    }
  }
  leases_[lease_id] = Lease{request.actor_id(), slot, num_envs, 0, std::chrono::steady_clock::now(),
                            static_cast<uint32_t>(stream)};
  lease_of_actor_[request.actor_id()] = lease_id;
  counters_.leases_granted += 1;
  counters_.live_leases = static_cast<int>(leases_.size());

  v1::Lease lease;
  lease.set_actor_slot(slot);
  lease.set_seed_stream(static_cast<uint32_t>(stream));
  *lease.mutable_config() = options_.config;
  lease.set_policy_version(version_);
  lease.set_num_envs(num_envs);
  lease.set_lease_id(lease_id);
  return lease;
}

uint64_t LearnerHub::StreamOpened(uint64_t lease_id) {
  MutexLock lock(&mu_);
  counters_.open_streams += 1;
  const uint64_t stream_id = ++next_stream_id_;
  const auto it = leases_.find(lease_id);
  if (it != leases_.end()) Bind(lease_id, it->second, stream_id);
  return stream_id;
}

bool LearnerHub::Bind(uint64_t lease_id, Lease& lease, uint64_t stream_id) {
  if (lease.stream == 0 && lease_of_stream_.count(stream_id) == 0) {
    lease.stream = stream_id;
    lease_of_stream_[stream_id] = lease_id;
    counters_.bound_streams = static_cast<int>(lease_of_stream_.size());
  }
  return lease.stream == stream_id;
}

void LearnerHub::EvictWaitingLeases(size_t keep) {
  std::vector<std::map<uint64_t, Lease>::iterator> waiting;
  for (auto it = leases_.begin(); it != leases_.end(); ++it) {
    if (it->second.stream == 0) waiting.push_back(it);
  }
  if (waiting.size() <= keep) return;
  std::sort(waiting.begin(), waiting.end(),
            [](const auto& a, const auto& b) { return a->second.granted < b->second.granted; });
  const size_t evict = waiting.size() - keep;
  for (size_t i = 0; i < evict; ++i) ReleaseLease(waiting[i]);
  counters_.leases_evicted += static_cast<int64_t>(evict);
}

void LearnerHub::ReleaseLease(std::map<uint64_t, Lease>::iterator it) {
  used_slots_.erase(it->second.slot);
  if (!it->second.trained_on) unused_seed_streams_.insert(it->second.seed_stream);
  if (it->second.stream != 0) lease_of_stream_.erase(it->second.stream);
  const auto by_actor = lease_of_actor_.find(it->second.actor_id);
  if (by_actor != lease_of_actor_.end() && by_actor->second == it->first) {
    lease_of_actor_.erase(by_actor);
  }
  leases_.erase(it);
  counters_.live_leases = static_cast<int>(leases_.size());
  counters_.bound_streams = static_cast<int>(lease_of_stream_.size());
}

void LearnerHub::StreamClosed(uint64_t stream_id) {
  MutexLock lock(&mu_);
  counters_.open_streams -= 1;
  const auto held = lease_of_stream_.find(stream_id);
  if (held == lease_of_stream_.end()) return;
  const auto it = leases_.find(held->second);
  if (it != leases_.end()) {
    ReleaseLease(it);
  } else {
    lease_of_stream_.erase(held);
    counters_.bound_streams = static_cast<int>(lease_of_stream_.size());
  }
}

absl::Status LearnerHub::Submit(v1::TrajectoryChunk chunk, int64_t bytes,
                                std::shared_ptr<AckSink> sink, uint64_t stream_id) {
  // Tensor checks need the lease's K but not the lock; look the lease up first.
  Lease lease;
  {
    MutexLock lock(&mu_);
    CountReceived(bytes);
    if (done_) {
      return Reject(absl::StatusCode::kFailedPrecondition, ChunkRefusal::kTrainingDone,
                    "this run has finished");
    }
    const auto it = leases_.find(chunk.lease_id());
    if (it == leases_.end()) {
      return Reject(absl::StatusCode::kInvalidArgument, ChunkRefusal::kUnknownLease,
                    absl::StrCat("lease ", chunk.lease_id(), " is not live"));
    }
    if (!Bind(it->first, it->second, stream_id)) {
      return Reject(
          absl::StatusCode::kInvalidArgument, ChunkRefusal::kWrongStream,
          absl::StrCat("lease ", chunk.lease_id(),
                       " is held by another stream, or this stream holds another lease"));
    }
    lease = it->second;
  }
  const uint64_t lease_id = chunk.lease_id();
  if (chunk.actor_slot() != lease.slot) {
    MutexLock lock(&mu_);
    return Reject(
        absl::StatusCode::kInvalidArgument, ChunkRefusal::kSlotMismatch,
        absl::StrCat("chunk says slot ", chunk.actor_slot(), ", the lease has ", lease.slot));
  }
  const ChunkSpec spec{options_.config.ppo().num_steps(), lease.num_envs, options_.obs_dim,
                       options_.gru_hidden};
  if (bytes > MaxChunkBytes(spec)) {
    MutexLock lock(&mu_);
    return Reject(absl::StatusCode::kResourceExhausted, ChunkRefusal::kTooLarge,
                  absl::StrCat(bytes, " bytes; a chunk of this lease has at most ",
                               MaxChunkBytes(spec)));
  }
  const absl::Status tensors = ValidateChunkTensors(chunk, spec);
  MutexLock lock(&mu_);
  if (!tensors.ok()) {
    return Reject(absl::StatusCode::kInvalidArgument, ChunkRefusal::kInvalidTensor,
                  tensors.message());
  }
  if (chunk.policy_version() > version_ || chunk.policy_version() < 0) {
    return Reject(absl::StatusCode::kInvalidArgument, ChunkRefusal::kFutureVersion,
                  absl::StrCat("chunk of version ", chunk.policy_version(),
                               ", the learner is at ", version_));
  }
  auto last = last_sequence_.find(lease.actor_id);
  if (last != last_sequence_.end() && chunk.sequence() <= last->second) {
    return Reject(absl::StatusCode::kAlreadyExists, ChunkRefusal::kDuplicateSequence,
                  absl::StrCat("sequence ", chunk.sequence(), " after ", last->second));
  }
  const int64_t max_jump = options_.config.distributed().credits() + kSequenceJumpMargin;
  if (chunk.sequence() < 0 ||
      (last != last_sequence_.end() && chunk.sequence() - last->second > max_jump)) {
    return Reject(
        absl::StatusCode::kInvalidArgument, ChunkRefusal::kSequenceJump,
        absl::StrCat("sequence ", chunk.sequence(), " after ",
                     last != last_sequence_.end() ? last->second : -1, " (at most ", max_jump,
                     " ahead)"));
  }
  if (queue_.size() >= static_cast<size_t>(options_.config.distributed().queue_capacity())) {
    return Reject(
        absl::StatusCode::kResourceExhausted, ChunkRefusal::kQueueFull,
        absl::StrCat(queue_.size(), " chunks queued; the actor exceeded its credits"));
  }
  last_sequence_[lease.actor_id] = chunk.sequence();
  const auto live = leases_.find(lease_id);  // released while the tensors were checked?
  if (live != leases_.end()) live->second.trained_on = true;
  queue_.push_back(QueuedChunk{std::move(chunk), std::move(sink), lease.actor_id, bytes});
  return absl::OkStatus();
}

absl::Status LearnerHub::RefuseUndecodable(int64_t bytes) {
  MutexLock lock(&mu_);
  CountReceived(bytes);
  return Reject(absl::StatusCode::kInvalidArgument, ChunkRefusal::kUndecodable,
                absl::StrCat(bytes, " bytes that are not a TrajectoryChunk"));
}

void LearnerHub::CountUnauthenticated(const std::string& reason) {
  MutexLock lock(&mu_);
  counters_.unauthenticated_by_reason[reason] += 1;
  if (options_.metrics != nullptr) options_.metrics->OnUnauthenticated(reason);
}

void LearnerHub::CountReceived(int64_t bytes) {
  counters_.chunks_received += 1;
  counters_.bytes_received += bytes;
  if (options_.metrics != nullptr) options_.metrics->OnChunkReceived(bytes);
}

void LearnerHub::CountStreamCut(const std::string& reason) {
  MutexLock lock(&mu_);
  counters_.streams_cut_by_reason[reason] += 1;
}

void LearnerHub::AddWatcher(WeightsWatcher* watcher) {
  MutexLock lock(&mu_);
  watchers_.insert(watcher);
  if (current_ != nullptr) watcher->Offer(current_);
  if (done_) watcher->OfferDone();
}

size_t LearnerHub::watcher_count() const {
  MutexLock lock(&mu_);
  return watchers_.size();
}

void LearnerHub::RemoveWatcher(WeightsWatcher* watcher) {
  MutexLock lock(&mu_);
  watchers_.erase(watcher);
}

bool LearnerHub::Pop(QueuedChunk* out, std::chrono::milliseconds timeout) {
  MutexLock lock(&mu_);
  const auto ready = [this]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) { return !queue_.empty(); };
  if (!mu_.AwaitWithTimeout(ready, timeout)) return false;
  *out = std::move(queue_.front());
  queue_.pop_front();
  return true;
}

std::deque<QueuedChunk> LearnerHub::Drain() {
  MutexLock lock(&mu_);
  std::deque<QueuedChunk> out;
  out.swap(queue_);
  return out;
}

void LearnerHub::Publish(int64_t version, std::string bytes) {
  auto weights = std::make_shared<PublishedWeights>();
  weights->version = version;
  weights->bytes = std::move(bytes);
  MutexLock lock(&mu_);
  version_ = version;
  current_ = std::move(weights);
  for (WeightsWatcher* w : watchers_) w->Offer(current_);
}

void LearnerHub::FinishTraining() {
  MutexLock lock(&mu_);
  done_ = true;
  for (WeightsWatcher* w : watchers_) w->OfferDone();
}

int LearnerHub::ExpireUnstreamedLeases(std::chrono::steady_clock::duration max_age) {
  MutexLock lock(&mu_);
  const auto now = std::chrono::steady_clock::now();
  int expired = 0;
  for (auto it = leases_.begin(); it != leases_.end();) {
    const auto next = std::next(it);
    if (it->second.stream == 0 && now - it->second.granted >= max_age) {
      ReleaseLease(it);
      ++expired;
    }
    it = next;
  }
  counters_.leases_expired += expired;
  return expired;
}

std::map<uint64_t, int> LearnerHub::StreamingLeaseEnvs() const {
  MutexLock lock(&mu_);
  std::map<uint64_t, int> out;
  for (const auto& [id, lease] : leases_) {
    if (lease.stream != 0) out[id] = lease.num_envs;
  }
  return out;
}

int64_t LearnerHub::version() const {
  MutexLock lock(&mu_);
  return version_;
}

size_t LearnerHub::queue_depth() const {
  MutexLock lock(&mu_);
  return queue_.size();
}

HubCounters LearnerHub::counters() const {
  MutexLock lock(&mu_);
  return counters_;
}

}  // namespace crowdrl::learner
