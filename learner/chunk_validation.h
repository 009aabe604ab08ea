// Validation of one untrusted TrajectoryChunk against the run's layout:
// every tensor float32 with the exact shape, byte count and finite values,
// starts / dones in {0, 1}, the episode list sane. No LibTorch: this runs on
// the gRPC threads before anything is decoded, and is the fuzzing target.
#ifndef CROWDRL_LEARNER_CHUNK_VALIDATION_H_
#define CROWDRL_LEARNER_CHUNK_VALIDATION_H_

#include <cstdint>

#include "absl/status/status.h"
#include "crowdrl/v1/learner.pb.h"

namespace crowdrl::learner {

// The shapes a chunk of this run must have.
struct ChunkSpec {
  int64_t steps = 0;       // T = ppo.num_steps
  int64_t envs = 0;        // K of the sender's lease
  int64_t obs_dim = 0;     // D of the env observation
  int64_t gru_hidden = 0;  // G of the policy
};

// The largest serialized chunk of this shape: its tensors, one outcome per
// env step and a margin for the protobuf framing. A bigger one carries
// something it should not (the hub refuses it "too_large" before parsing).
int64_t MaxChunkBytes(const ChunkSpec& spec);

// OK or INVALID_ARGUMENT naming the field and what was wrong.
absl::Status ValidateChunkTensors(const v1::TrajectoryChunk& chunk, const ChunkSpec& spec);

}  // namespace crowdrl::learner

#endif  // CROWDRL_LEARNER_CHUNK_VALIDATION_H_
