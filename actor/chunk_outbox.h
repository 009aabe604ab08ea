// The actor's chunks between "collected" and "acknowledged": the unacked list
// kept across sessions, the credit window of the current session, and the
// account of every chunk (accepted, duplicate, lost by reason).
//
// The rules (docs/distributed.md, "Actor"):
// - a chunk stays in the outbox until the learner acknowledges it, whatever
//   the ack says; a broken session leaves it there for the next one;
// - a new session re-sends what is left, oldest first, relabelled with the new
//   lease; a chunk already sent 1 + max_resends times is dropped and counted
//   as lost ("undeliverable") instead;
// - at most `credits` chunks of a session are in flight (sent, not yet
//   acknowledged); every ack carries the learner's current window (>= 1);
// - an ack that is neither accepted nor ALREADY_EXISTS counts the chunk as
//   lost with the learner's reason ("refused" when it gives none, "other"
//   when it is not one of kChunkRefusalReasons).
//
// Thread-safe: the session loop adds and sends, the ack reader applies acks.
// No network and no LibTorch, so the rules are unit-tested without a network
// (tests/actor/chunk_outbox_test.cc).
#ifndef CROWDRL_ACTOR_CHUNK_OUTBOX_H_
#define CROWDRL_ACTOR_CHUNK_OUTBOX_H_

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/time/time.h"
#include "common/mutex.h"
#include "crowdrl/v1/learner.pb.h"

namespace crowdrl::actor {

inline constexpr int kMaxResends = 3;

// Why the actor itself counts a chunk as lost, beside the learner's refusal
// reasons (kChunkRefusalReasons): sent too often, still unacknowledged when
// the actor exits, refused without a reason, refused with a reason this
// actor does not know (a newer learner, or a hostile one: the set of labels
// stays bounded).
inline constexpr const char* kActorLossReasons[] = {"undeliverable", "unacknowledged_at_exit",
                                                    "refused", "other"};

struct OutboxCounts {
  int64_t chunks_sent = 0;         // first sends
  int64_t chunks_resent = 0;       // re-sends after a reconnect
  int64_t chunks_accepted = 0;     // acknowledged as used for training
  int64_t accepted_env_steps = 0;  // env steps of those
  int64_t chunks_duplicate = 0;    // re-sent, but the learner had it already
  int64_t chunks_lost = 0;         // refused, or undeliverable
  std::map<std::string, int64_t> lost_by_reason;
};

// What one ack meant for the chunk it names.
struct AckEffect {
  enum Kind { kAccepted, kDuplicate, kLost };
  Kind kind = kLost;
  std::string lost_reason;  // kLost only
};

// The chunks a new session sends before new ones.
struct Resend {
  std::vector<v1::TrajectoryChunk> chunks;  // oldest first, relabelled
  int undeliverable = 0;                    // dropped as lost instead
};

class ChunkOutbox {
 public:
  explicit ChunkOutbox(int max_resends = kMaxResends) : max_resends_(max_resends) {}

  // Starts a session: nothing in flight, `credits` (at least 1), not broken,
  // no progress yet. Returns what is left from earlier sessions, each chunk
  // counted as re-sent (and taking a credit when it is sent, like any other).
  Resend BeginSession(int64_t lease_id, int32_t actor_slot, int credits);

  // Records a newly collected chunk; it counts as sent the first time.
  void Add(const v1::TrajectoryChunk& chunk);

  // Takes one credit for a send. Waits until fewer chunks are in flight than
  // the window allows; false when the stream broke, `timeout` passed or
  // `stop()` became true first (checked every 100 ms).
  bool AcquireCredit(absl::Duration timeout, const std::function<bool()>& stop);

  // Applies one ack from the learner (the ack reader thread).
  AckEffect OnAck(const v1::ChunkAck& ack);

  // The ack stream ended: waiters give up, AcquireCredit fails until the
  // next BeginSession.
  void MarkBroken();

  // Waits until every chunk sent in this session is acknowledged, the stream
  // broke, or `timeout` passed.
  void WaitDrained(absl::Duration timeout);

  // Counts every chunk still unacknowledged as lost with `reason` and empties
  // the outbox (the actor is exiting). Returns how many there were.
  int AbandonAll(const std::string& reason);

  // An accepted ack arrived in this session (the reconnect backoff resets).
  bool progressed() const;
  // Sync mode: the sequence of the last ack that asked for another chunk
  // (send_more), -1 before any.
  int64_t more_wanted_sequence() const;
  size_t unacked() const;
  int in_flight() const;
  int credits() const;
  OutboxCounts counts() const;

 private:
  struct Pending {
    v1::TrajectoryChunk chunk;
    int sends = 0;
  };
  void CountLost(const std::string& reason) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  const int max_resends_;
  mutable Mutex mu_;
  std::deque<Pending> unacked_ ABSL_GUARDED_BY(mu_);  // oldest first
  int in_flight_ ABSL_GUARDED_BY(mu_) = 0;
  int credits_ ABSL_GUARDED_BY(mu_) = 1;
  bool broken_ ABSL_GUARDED_BY(mu_) = false;
  bool progressed_ ABSL_GUARDED_BY(mu_) = false;
  // Atomic, not under mu_: read inside the weights mailbox's wait condition.
  std::atomic<int64_t> more_wanted_sequence_{-1};
  OutboxCounts counts_ ABSL_GUARDED_BY(mu_);
};

}  // namespace crowdrl::actor

#endif  // CROWDRL_ACTOR_CHUNK_OUTBOX_H_
