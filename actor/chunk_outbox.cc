#include "actor/chunk_outbox.h"

#include <algorithm>

#include "common/protocol.h"
#include "grpcpp/support/status_code_enum.h"

namespace crowdrl::actor {
namespace {

std::string LossReason(const std::string& learner_reason) {
  if (learner_reason.empty()) return "refused";
  for (const char* known : kChunkRefusalReasons) {
    if (learner_reason == known) return learner_reason;
  }
  return "other";
}

}  // namespace

Resend ChunkOutbox::BeginSession(int64_t lease_id, int32_t actor_slot, int credits) {
  MutexLock lock(&mu_);
  in_flight_ = 0;
  credits_ = std::max(1, credits);
  broken_ = false;
  progressed_ = false;
  more_wanted_sequence_ = -1;
  Resend resend;
  for (auto it = unacked_.begin(); it != unacked_.end();) {
    if (it->sends > max_resends_) {
      CountLost("undeliverable");
      resend.undeliverable += 1;
      it = unacked_.erase(it);
      continue;
    }
    it->chunk.set_lease_id(lease_id);
    it->chunk.set_actor_slot(actor_slot);
    it->sends += 1;
    resend.chunks.push_back(it->chunk);
    ++it;
  }
  counts_.chunks_resent += static_cast<int64_t>(resend.chunks.size());
  return resend;
}

void ChunkOutbox::Add(const v1::TrajectoryChunk& chunk) {
  MutexLock lock(&mu_);
  unacked_.push_back(Pending{chunk, 1});
  counts_.chunks_sent += 1;
}

bool ChunkOutbox::AcquireCredit(absl::Duration timeout, const std::function<bool()>& stop) {
  const absl::Time deadline = absl::Now() + timeout;
  MutexLock lock(&mu_);
  const auto free = [this]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
    return broken_ || in_flight_ < credits_;
  };
  while (!free()) {
    const absl::Time now = absl::Now();
    if (now >= deadline || stop()) return false;
    const absl::Duration wait = std::min(deadline - now, absl::Milliseconds(100));
    mu_.AwaitWithTimeout(free, absl::ToChronoNanoseconds(wait));
  }
  if (broken_) return false;
  in_flight_ += 1;
  return true;
}

AckEffect ChunkOutbox::OnAck(const v1::ChunkAck& ack) {
  MutexLock lock(&mu_);
  for (auto it = unacked_.begin(); it != unacked_.end(); ++it) {
    if (it->chunk.sequence() != ack.sequence()) continue;
    unacked_.erase(it);
    in_flight_ = std::max(0, in_flight_ - 1);
    break;
  }
  credits_ = std::max(1, ack.credits());
  if (ack.send_more()) more_wanted_sequence_ = ack.sequence();
  AckEffect effect;
  if (ack.accepted()) {
    effect.kind = AckEffect::kAccepted;
    counts_.chunks_accepted += 1;
    counts_.accepted_env_steps += ack.env_steps();
    progressed_ = true;
  } else if (ack.code() == static_cast<int>(grpc::StatusCode::ALREADY_EXISTS)) {
    effect.kind = AckEffect::kDuplicate;
    counts_.chunks_duplicate += 1;
  } else {
    effect.kind = AckEffect::kLost;
    effect.lost_reason = LossReason(ack.reason());
    CountLost(effect.lost_reason);
  }
  return effect;
}

void ChunkOutbox::MarkBroken() {
  MutexLock lock(&mu_);
  broken_ = true;
}

void ChunkOutbox::WaitDrained(absl::Duration timeout) {
  MutexLock lock(&mu_);
  const auto drained = [this]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
    return in_flight_ == 0 || broken_;
  };
  mu_.AwaitWithTimeout(drained, absl::ToChronoNanoseconds(timeout));
}

int ChunkOutbox::AbandonAll(const std::string& reason) {
  MutexLock lock(&mu_);
  const int n = static_cast<int>(unacked_.size());
  for (int i = 0; i < n; ++i) CountLost(reason);
  unacked_.clear();
  in_flight_ = 0;
  return n;
}

void ChunkOutbox::CountLost(const std::string& reason) {
  counts_.chunks_lost += 1;
  counts_.lost_by_reason[reason] += 1;
}

bool ChunkOutbox::progressed() const {
  MutexLock lock(&mu_);
  return progressed_;
}

int64_t ChunkOutbox::more_wanted_sequence() const { return more_wanted_sequence_; }

size_t ChunkOutbox::unacked() const {
  MutexLock lock(&mu_);
  return unacked_.size();
}

int ChunkOutbox::in_flight() const {
  MutexLock lock(&mu_);
  return in_flight_;
}

int ChunkOutbox::credits() const {
  MutexLock lock(&mu_);
  return credits_;
}

OutboxCounts ChunkOutbox::counts() const {
  MutexLock lock(&mu_);
  return counts_;
}

}  // namespace crowdrl::actor
