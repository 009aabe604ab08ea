// Rollouts: T steps of an EnvBatch under the current policy, in the form PPO
// trains on. The one collector both the actor process and the in-process
// trainer use, so the two produce the same bytes from the same seeds.
#ifndef CROWDRL_POLICY_ROLLOUT_H_
#define CROWDRL_POLICY_ROLLOUT_H_

#include <cstdint>
#include <vector>

#include <torch/torch.h>

#include "env/crowd_env.h"
#include "env/env_batch.h"
#include "policy/networks.h"

namespace crowdrl::policy {

// T steps x E envs, time-major. The first step of every env sequence carries
// the recurrent state it started from. bootstrap_value is V of the
// observation after the last step, computed where the data was collected
// (with the behaviour weights, as CrowdNav++ computes next_value).
struct RolloutBatch {
  torch::Tensor obs;        // [T, E, D]
  torch::Tensor starts;     // [T, E]: 1 where an episode begins at that obs
  torch::Tensor hidden0;    // [E, G]: GRU state before step 0
  torch::Tensor actions;    // [T, E, 2]
  torch::Tensor log_probs;  // [T, E]: behaviour log-probabilities
  torch::Tensor values;     // [T, E]: behaviour value estimates
  torch::Tensor rewards;    // [T, E]
  torch::Tensor dones;      // [T, E]: 1 when the episode ended at this step
  torch::Tensor bootstrap_value;  // [E]
  torch::Tensor bootstrap_obs;    // [E, D] (not needed by PPO; travels for completeness)
  int64_t steps() const { return actions.size(0); }
  int64_t envs() const { return actions.size(1); }
};

// Concatenates batches of equal T along the env axis.
RolloutBatch ConcatEnvs(const std::vector<RolloutBatch>& parts);
// Envs [0, count) of a batch (each env's trajectory is independent).
RolloutBatch FirstEnvs(const RolloutBatch& batch, int64_t count);

// What a rollout saw besides the training tensors (for metrics).
struct RolloutInfo {
  std::vector<env::EpisodeSummary> finished;  // episodes that ended, in order
  env::RewardTerms term_sums;                  // per-term reward sums
  double risk_sum = 0.0;                       // sum of C(sigma) over steps x envs
  double env_seconds = 0.0;                    // wall time in EnvBatch::Step
  double inference_seconds = 0.0;              // wall time in the network
  std::vector<double> env_step_seconds;        // each EnvBatch::Step (all K envs)
  std::vector<double> inference_call_seconds;  // each batched network call
};

// Seed of the action-sampling generator of seed stream `stream`.
uint64_t SamplingSeed(uint32_t run_seed, uint32_t stream);

class RolloutCollector {
 public:
  // `envs` must be Reset() and outlive the collector.
  RolloutCollector(env::EnvBatch* envs, int gru_hidden, uint64_t sampling_seed);

  // T steps with stochastic actions from `net`; the recurrent state and the
  // episode-start flags carry over to the next call.
  RolloutBatch Collect(ActorCritic& net, int64_t steps, RolloutInfo* info);

 private:
  env::EnvBatch* envs_;
  at::Generator generator_;
  torch::Tensor hidden_;  // [E, G]
  torch::Tensor starts_;  // [E]
};

}  // namespace crowdrl::policy

#endif  // CROWDRL_POLICY_ROLLOUT_H_
