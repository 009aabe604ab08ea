// RolloutBatch <-> v1::TrajectoryChunk, the wire form of T steps x K envs.
// Decoding trusts its input: the learner validates a chunk
// (learner/chunk_validation.h) before it decodes it.
#ifndef CROWDRL_POLICY_CHUNK_CODEC_H_
#define CROWDRL_POLICY_CHUNK_CODEC_H_

#include "crowdrl/v1/learner.pb.h"
#include "env/crowd_env.h"
#include "policy/rollout.h"

namespace crowdrl::policy {

// The tensors, reward-term sums and finished episodes; the caller sets
// actor_slot, lease_id, sequence and policy_version.
v1::TrajectoryChunk EncodeChunk(const RolloutBatch& batch, const RolloutInfo& info);
RolloutBatch DecodeChunk(const v1::TrajectoryChunk& chunk);

v1::EpisodeOutcome ToEpisodeOutcome(const env::EpisodeSummary& episode);

}  // namespace crowdrl::policy

#endif  // CROWDRL_POLICY_CHUNK_CODEC_H_
