#include "learner/local_trainer.h"

#include "common/config.h"
#include "policy/policy.h"

namespace crowdrl::learner {

absl::StatusOr<std::unique_ptr<LocalTrainer>> LocalTrainer::Create(
    const v1::RunConfig& config) {
  absl::StatusOr<policy::ActorCritic> net = policy::MakeNetwork(config);
  if (!net.ok()) return net.status();
  return std::unique_ptr<LocalTrainer>(new LocalTrainer(config, *net));
}

LocalTrainer::LocalTrainer(const v1::RunConfig& config, policy::ActorCritic net)
    : config_(config),
      envs_(config.ppo().num_envs(), ToEnvParams(config.env()),
            ToRewardParams(config.reward()), nullptr, config.seed()),
      ppo_(net, config.ppo(), config.seed()) {
  envs_.Reset();
  hidden_ = torch::zeros({config.ppo().num_envs(), net->dims().gru_hidden});
  starts_ = torch::ones({config.ppo().num_envs()});
}

RolloutBatch LocalTrainer::Collect() {
  const int64_t steps = config_.ppo().num_steps();
  const int64_t envs = envs_.size();
  const int64_t dim = envs_.observation_size();
  RolloutBatch b;
  b.obs = torch::empty({steps, envs, dim});
  b.starts = torch::empty({steps, envs});
  b.hidden0 = hidden_.clone();
  b.actions = torch::empty({steps, envs, 2});
  b.log_probs = torch::empty({steps, envs});
  b.values = torch::empty({steps, envs});
  b.rewards = torch::empty({steps, envs});
  b.dones = torch::empty({steps, envs});
  policy::ActorCritic& net = ppo_.net();
  net->eval();
  std::vector<double> actions(2 * envs);
  auto current_obs = [&]() {
    return torch::from_blob(const_cast<float*>(envs_.observations().data()), {envs, dim},
                            torch::kFloat32);
  };
  for (int64_t t = 0; t < steps; ++t) {
    b.obs[t].copy_(current_obs());
    b.starts[t].copy_(starts_);
    const policy::ActResult r =
        policy::Act(net, b.obs[t], hidden_, starts_, /*deterministic=*/false, &ppo_.generator());
    hidden_ = r.hidden;
    b.actions[t].copy_(r.action);
    b.log_probs[t].copy_(r.log_prob);
    b.values[t].copy_(r.value);
    const auto a = r.action.accessor<float, 2>();
    for (int64_t i = 0; i < envs; ++i) {
      actions[2 * i] = a[i][0];
      actions[2 * i + 1] = a[i][1];
    }
    envs_.Step(actions.data());
    for (int64_t i = 0; i < envs; ++i) {
      b.rewards[t][i] = envs_.rewards()[i];
      b.dones[t][i] = static_cast<float>(envs_.dones()[i]);
    }
    starts_ = b.dones[t].clone();
  }
  // V of the observation after the last step; hidden_ and starts_ stay as
  // they are for the next rollout.
  const torch::Tensor next_obs = current_obs().clone();
  b.bootstrap_value =
      policy::Act(net, next_obs, hidden_, starts_, /*deterministic=*/true, nullptr).value;
  return b;
}

PpoStats LocalTrainer::Iterate() {
  ppo_.SetLearningRate(ppo_.LearningRate(counters_.env_steps));
  const RolloutBatch batch = Collect();
  const PpoStats stats = ppo_.Update(batch);
  counters_.updates += 1;
  counters_.env_steps += batch.steps() * batch.envs();
  counters_.policy_version += 1;
  return stats;
}

}  // namespace crowdrl::learner
