// The actor process: K envs stepped with local batched inference of the
// latest weights, chunks of T steps streamed to the learner.
//
// A session is Register (the lease: slot, seed stream, run config, K) +
// WatchPolicy (weights) + StreamTrajectories (chunks up, acks down). When any
// of them breaks, the actor tears the session down, waits a capped
// exponential backoff with jitter, registers again and carries on. Chunks the
// learner has not acknowledged are kept and re-sent in the next session (at
// most kMaxResends times); a chunk the learner refuses or that cannot be
// delivered is counted as lost, never dropped silently.
//
// The parts: LearnerClient (the RPCs), WeightsMailbox (weights from the
// watch thread), ChunkOutbox (unacked chunks, credits, resends and their
// account) and ActorMetrics; actor.cc runs sessions out of them.
#ifndef CROWDRL_ACTOR_ACTOR_H_
#define CROWDRL_ACTOR_ACTOR_H_

#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "actor/chunk_outbox.h"
#include "common/security_files.h"

namespace crowdrl::actor {

struct ActorOptions {
  std::string learner_address;  // HOST:PORT
  int num_envs = 0;             // K; 0 = the run config's distributed.envs_per_actor
  std::string actor_id;         // empty: generated (host, pid, random)
  std::string summary_path;     // JSON counters at exit (optional)
  // Stop after this many seconds even if the run goes on (0 = never).
  double max_seconds = 0.0;
  // HOST:PORT of the Prometheus endpoint (port 0: any free one); empty: none.
  std::string metrics_address;
  // TLS, client certificate and shared token (common/security.h).
  SecurityFiles security;
};

struct ActorStats {
  int64_t env_steps = 0;           // stepped by this process
  int64_t episodes = 0;            // finished
  OutboxCounts chunks;             // sent, re-sent, accepted, lost by reason
  int64_t sessions = 0;            // successful registrations
  int64_t reconnects = 0;          // sessions after the first
  int64_t weight_updates = 0;      // versions loaded
  int64_t last_version = -1;       // version of the weights in use
  bool training_done = false;      // the learner said the run finished
};

class Actor {
 public:
  explicit Actor(ActorOptions options);
  ~Actor();

  // Runs until the learner finishes the run (OK), a stop signal (OK) or
  // max_seconds (OK); an unusable lease is retried like a broken session.
  // Errors for bad options and when the learner refuses the credentials
  // (UNAUTHENTICATED: retrying would not help).
  absl::Status Run();
  ActorStats stats() const;
  // Starts the metrics endpoint (Run() does it if not done); returns the
  // HOST:PORT bound.
  absl::StatusOr<std::string> StartMetrics();

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace crowdrl::actor

#endif  // CROWDRL_ACTOR_ACTOR_H_
