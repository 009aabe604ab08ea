// Validation of one untrusted TrajectoryChunk against the run's layout:
// every tensor float32 with the exact shape, byte count and finite values
// within the magnitude bounds below, starts / dones in {0, 1}, every episode
// outcome a known enum value with values its step count can give. No
// LibTorch: this runs on the gRPC threads before anything is decoded, and is
// the fuzzing target.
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

// Magnitudes no honest actor comes near (docs/reliability.md), far enough
// out that no configuration does either, near enough that nothing within them
// overflows float32 in the loss: 1e6^2 is 1e12.
struct ChunkBounds {
  float observation = 1e6f;  // |x|: positions (m), velocities (m/s), radii
  float hidden = 1.001f;     // |h|: a GRU state lies in [-1, 1]
  float action = 1e3f;       // |a| (m/s) before clipping to v_pref
  float log_prob = 1e6f;     // |log pi(a|s)| of the behaviour policy
  float value = 1e6f;        // |V(s)|
  float reward = 1e4f;       // |r| of one step (the adaptive reward's worst is ~1e2)
  int32_t episode_steps = 1 << 20;
  double step_length_m = 1e3;  // path length one step can add
  double step_seconds = 1e3;   // navigation time one step can add
};

// The largest serialized chunk of this shape: its tensors, one outcome per
// env step and a margin for the protobuf framing. A bigger one carries
// something it should not (the hub refuses it "too_large" before parsing).
int64_t MaxChunkBytes(const ChunkSpec& spec);

// OK or INVALID_ARGUMENT naming the field and what was wrong.
absl::Status ValidateChunkTensors(const v1::TrajectoryChunk& chunk, const ChunkSpec& spec);

}  // namespace crowdrl::learner

#endif  // CROWDRL_LEARNER_CHUNK_VALIDATION_H_
