// What the learner loop does with a chunk the hub let through: the sync and
// async acceptance rules (stale versions, surplus envs, a chunk that fits
// only in part), decoding, and the PPO batch being assembled from the chunks
// it took. No I/O, no clock: the loop acknowledges, the fuzz target
// (tests/fuzz/learner_fuzzer.cc) drives it with hostile chunks.
#ifndef CROWDRL_LEARNER_BATCH_ASSEMBLER_H_
#define CROWDRL_LEARNER_BATCH_ASSEMBLER_H_

#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "common/protocol.h"
#include "crowdrl/v1/config.pb.h"
#include "crowdrl/v1/learner.pb.h"
#include "policy/rollout.h"

namespace crowdrl::learner {

// Outcome counts and summed return of some episodes. Kinds outside the enum
// never get here (chunk validation refuses them) and would count as nothing.
struct OutcomeCounts {
  double reach_goal = 0, collision = 0, timeout = 0, returns = 0;
};
template <typename Episodes>
OutcomeCounts CountOutcomes(const Episodes& episodes) {
  OutcomeCounts c;
  for (const v1::EpisodeOutcome& e : episodes) {
    c.returns += e.episode_return();
    if (e.kind() == v1::EpisodeOutcome::KIND_REACH_GOAL) c.reach_goal += 1;
    if (e.kind() == v1::EpisodeOutcome::KIND_COLLISION) c.collision += 1;
    if (e.kind() == v1::EpisodeOutcome::KIND_TIMEOUT) c.timeout += 1;
  }
  return c;
}

class BatchAssembler {
 public:
  // What became of one chunk.
  struct Decision {
    bool used = false;
    // When not used: kStaleVersion or kSurplus.
    ChunkRefusal drop_reason = ChunkRefusal::kStaleVersion;
    int64_t envs_taken = 0;   // of its K envs (sync: fewer when it overfilled)
    // Sync: the other actors with a stream cannot fill the batch, so this one
    // should send another chunk with the same weights.
    bool send_more = false;
  };
  // A complete batch and what came with it.
  struct Batch {
    policy::RolloutBatch rollout;  // envs concatenated; sync: in slot order
    std::vector<v1::EpisodeOutcome> episodes;
    std::vector<int64_t> lags;  // policy lag of each chunk
    int chunks = 0;
    double mean_lag = 0.0;
  };
  // Rewards of a decoded chunk with all its K envs, before any is cut
  // (return scaling tracks every env of a lease); may be empty.
  using ScaleRewards = std::function<void(policy::RolloutBatch*, uint64_t lease_id)>;
  // K of every lease that holds a stream (LearnerHub::StreamingLeaseEnvs).
  using StreamingLeases = std::function<std::map<uint64_t, int>()>;

  BatchAssembler(const v1::RunConfig& config, ScaleRewards scale, StreamingLeases streaming);

  // Decides on a chunk the hub accepted (shapes and lease already checked),
  // with the learner at `current_version`; a used chunk is decoded and kept.
  Decision Add(const v1::TrajectoryChunk& chunk, int64_t current_version);
  // ppo.num_envs envs are in (async: possibly up to K - 1 more).
  bool full() const { return envs_ >= wanted_; }
  // Chunks held for the next batch (unused when the run stops now).
  size_t pending_chunks() const { return parts_.size(); }
  // Sync: chunks of which only the first envs fitted, so far.
  int64_t partial_chunks() const { return partial_chunks_; }
  // The batch so far (call when full()); starts the next one.
  Batch Take();

 private:
  struct Part {
    int slot = 0;
    int64_t lag = 0;
    policy::RolloutBatch batch;
    std::vector<v1::EpisodeOutcome> episodes;
  };
  const bool sync_;
  const int64_t wanted_;
  const int64_t max_policy_lag_;
  ScaleRewards scale_;
  StreamingLeases streaming_;
  std::vector<Part> parts_;
  int64_t envs_ = 0;
  std::set<uint64_t> delivered_;  // sync: leases with a chunk in the batch
  int64_t partial_chunks_ = 0;
};

}  // namespace crowdrl::learner

#endif  // CROWDRL_LEARNER_BATCH_ASSEMBLER_H_
