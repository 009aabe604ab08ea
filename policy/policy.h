// A policy = the actor-critic network + its observation layout, built from a
// run config; inference for a batch of envs with the recurrent state.
#ifndef CROWDRL_POLICY_POLICY_H_
#define CROWDRL_POLICY_POLICY_H_

#include <memory>

#include <torch/torch.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "crowdrl/v1/config.pb.h"
#include "policy/networks.h"

namespace crowdrl::policy {

struct ActResult {
  torch::Tensor action;    // [B, 2] m/s (unclipped; the env scales to v_pref)
  torch::Tensor log_prob;  // [B] behaviour log-probability of action
  torch::Tensor value;     // [B]
  torch::Tensor hidden;    // [B, G] state after this step
};

// Builds the network of config.policy for the observation layout of
// config.env (slot size from env.predictor and env.predict_steps), with
// weights initialised from config.seed.
absl::StatusOr<ActorCritic> MakeNetwork(const v1::RunConfig& config);

// Slot size of the env observation under `env` (mirrors env::CrowdEnv).
int SlotSizeFor(const v1::EnvConfig& env);

// INVALID_ARGUMENT when `env`'s observation layout (env.predictor,
// env.predict_steps) is not the one `net` reads: a checkpoint's config
// changed by --set must still fit its network.
absl::Status CheckSlotSize(const v1::EnvConfig& env, const ActorCritic& net);

// One inference step without gradients (ActorCriticImpl::Step). obs: [B, D]; hidden: [B, G];
// starts: [B] (1 = first step of an episode, the state is zeroed).
// deterministic: the Gaussian mean; else a sample drawn with `generator`.
ActResult Act(ActorCritic& net, const torch::Tensor& obs, const torch::Tensor& hidden,
              const torch::Tensor& starts, bool deterministic,
              at::Generator* generator);

}  // namespace crowdrl::policy

#endif  // CROWDRL_POLICY_POLICY_H_
