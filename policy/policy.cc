#include "policy/policy.h"

#include "absl/strings/str_cat.h"
#include "config/env_params.h"
#include "env/crowd_env.h"

namespace crowdrl::policy {

int SlotSizeFor(const v1::EnvConfig& env) {
  return env::CrowdEnv::SlotSize(ToEnvParams(env));
}

absl::Status CheckSlotSize(const v1::EnvConfig& env, const ActorCritic& net) {
  if (SlotSizeFor(env) == net->dims().slot_size) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(
      "env.predictor / env.predict_steps give ", SlotSizeFor(env),
      " numbers per human slot, but the checkpoint's network reads ", net->dims().slot_size));
}

absl::StatusOr<ActorCritic> MakeNetwork(const v1::RunConfig& config) {
  absl::StatusOr<NetworkDims> dims = DimsFor(config.policy(), SlotSizeFor(config.env()));
  if (!dims.ok()) return dims.status();
  torch::manual_seed(config.seed());
  return ActorCritic(*dims);
}

ActResult Act(ActorCritic& net, const torch::Tensor& obs, const torch::Tensor& hidden,
              const torch::Tensor& starts, bool deterministic,
              at::Generator* generator) {
  torch::NoGradGuard no_grad;
  const ActorCriticOutput out = net->Step(obs, hidden, starts);
  ActResult r;
  if (deterministic) {
    r.action = out.mean;
  } else {
    const torch::Tensor noise =
        generator != nullptr
            ? torch::randn(out.mean.sizes(), *generator, torch::kFloat32)
            : torch::randn(out.mean.sizes(), torch::kFloat32);
    r.action = out.mean + noise * torch::exp(net->log_std());
  }
  r.log_prob = GaussianLogProb(out.mean, net->log_std(), r.action);
  r.value = out.value;
  r.hidden = out.hidden;
  return r;
}

}  // namespace crowdrl::policy
