// PPO: Schulman et al., "Proximal Policy Optimization Algorithms", 2017
// (clipped surrogate, Eq. 7); GAE: Schulman et al. 2016, Eq. 16.
#include "learner/ppo.h"

#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>
#include <chrono>

namespace crowdrl::learner {

Advantages ComputeGae(const torch::Tensor& rewards, const torch::Tensor& values,
                      const torch::Tensor& dones, const torch::Tensor& bootstrap_value,
                      double gamma, double lambda) {
  const int64_t steps = rewards.size(0);
  Advantages out;
  out.advantages = torch::zeros_like(rewards);
  torch::Tensor gae = torch::zeros_like(bootstrap_value);
  torch::Tensor next_value = bootstrap_value;
  for (int64_t t = steps - 1; t >= 0; --t) {
    const torch::Tensor nonterminal = 1.0 - dones[t];
    const torch::Tensor delta = rewards[t] + gamma * next_value * nonterminal - values[t];
    gae = delta + gamma * lambda * nonterminal * gae;
    out.advantages[t] = gae;
    next_value = values[t];
  }
  out.returns = out.advantages + values;
  return out;
}

LossTerms ComputePpoLoss(const torch::Tensor& log_probs, const torch::Tensor& old_log_probs,
                         const torch::Tensor& advantages, const torch::Tensor& values,
                         const torch::Tensor& old_values, const torch::Tensor& returns,
                         const torch::Tensor& entropy, const v1::PpoConfig& c) {
  LossTerms l;
  const torch::Tensor log_ratio = log_probs - old_log_probs;
  const torch::Tensor ratio = torch::exp(log_ratio).clamp_max(c.max_ratio());
  const torch::Tensor surr1 = ratio * advantages;
  const torch::Tensor surr2 =
      torch::clamp(ratio, 1.0 - c.clip_param(), 1.0 + c.clip_param()) * advantages;
  l.policy_loss = -torch::min(surr1, surr2).mean();
  if (c.clip_value_loss()) {
    const torch::Tensor clipped =
        old_values + (values - old_values).clamp(-c.clip_param(), c.clip_param());
    l.value_loss =
        0.5 * torch::max((values - returns).pow(2), (clipped - returns).pow(2)).mean();
  } else {
    l.value_loss = 0.5 * (values - returns).pow(2).mean();
  }
  l.entropy = entropy.mean();
  l.total = c.value_loss_coef() * l.value_loss + l.policy_loss - c.entropy_coef() * l.entropy;
  torch::NoGradGuard no_grad;
  const torch::Tensor raw_ratio = torch::exp(log_ratio);
  l.approx_kl = ((raw_ratio - 1.0) - log_ratio).mean();
  l.clip_fraction = ((raw_ratio - 1.0).abs() > c.clip_param()).to(torch::kFloat32).mean();
  return l;
}

PpoLearner::PpoLearner(policy::ActorCritic net, const v1::PpoConfig& config, uint64_t seed)
    : net_(std::move(net)),
      config_(config),
      generator_(at::make_generator<at::CPUGeneratorImpl>(seed)) {
  optimizer_ = std::make_unique<torch::optim::Adam>(
      net_->parameters(), torch::optim::AdamOptions(config_.lr()).eps(config_.adam_eps()));
  if (config_.return_scaling()) {
    scaler_.emplace(config_.gamma(), config_.return_scaling_clip());
  }
}

void PpoLearner::ScaleRewards(RolloutBatch* batch, uint64_t stream) {
  if (!scaler_.has_value()) return;
  batch->rewards = batch->rewards.to(torch::kFloat32).contiguous();
  const torch::Tensor dones = batch->dones.to(torch::kFloat32).contiguous();
  scaler_->Scale(batch->rewards.data_ptr<float>(), dones.data_ptr<float>(), batch->steps(),
                 batch->envs(), stream);
}

double PpoLearner::LearningRate(int64_t env_steps) const {
  if (!config_.linear_lr_decay()) return config_.lr();
  const double used =
      std::min(1.0, static_cast<double>(env_steps) / config_.total_env_steps());
  return config_.lr() * (1.0 - used);
}

void PpoLearner::SetLearningRate(double lr) {
  for (auto& group : optimizer_->param_groups()) {
    static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
  }
}

PpoStats PpoLearner::Update(const RolloutBatch& batch) {
  const auto start = std::chrono::steady_clock::now();
  const int64_t steps = batch.steps();
  const int64_t envs = batch.envs();
  const int64_t dim = batch.obs.size(2);
  net_->train();

  Advantages adv = ComputeGae(batch.rewards, batch.values, batch.dones, batch.bootstrap_value,
                              config_.gamma(), config_.gae_lambda());
  torch::Tensor advantages = adv.advantages;
  if (config_.normalize_advantages()) {
    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-5);
  }

  PpoStats stats;
  {
    const torch::Tensor residual = adv.returns - batch.values;
    const double var_returns = adv.returns.var().item<double>();
    stats.explained_variance =
        var_returns > 0 ? 1.0 - residual.var().item<double>() / var_returns : 0.0;
  }
  const torch::Tensor& obs = batch.obs;
  const torch::Tensor& starts = batch.starts;
  const int64_t per_minibatch = envs / config_.minibatches();
  int64_t updates = 0;
  for (int epoch = 0; epoch < config_.epochs(); ++epoch) {
    const torch::Tensor perm = torch::randperm(envs, generator_, torch::kLong);
    for (int m = 0; m < config_.minibatches(); ++m) {
      const torch::Tensor idx = perm.slice(0, m * per_minibatch, (m + 1) * per_minibatch);
      const int64_t n = idx.size(0);
      auto take = [&](const torch::Tensor& t) {
        return t.index_select(1, idx).reshape({steps * n});
      };
      const policy::ActorCriticOutput out =
          net_->Forward(obs.index_select(1, idx).reshape({steps * n, dim}),
                        batch.hidden0.index_select(0, idx), take(starts));
      const torch::Tensor actions = batch.actions.index_select(1, idx).reshape({steps * n, 2});
      const torch::Tensor log_probs =
          policy::GaussianLogProb(out.mean, net_->log_std(), actions);
      const LossTerms loss = ComputePpoLoss(
          log_probs, take(batch.log_probs), take(advantages), out.value, take(batch.values),
          take(adv.returns), policy::GaussianEntropy(net_->log_std(), steps * n), config_);
      optimizer_->zero_grad();
      loss.total.backward();
      const double grad_norm =
          torch::nn::utils::clip_grad_norm_(net_->parameters(), config_.max_grad_norm());
      optimizer_->step();
      stats.policy_loss += loss.policy_loss.item<double>();
      stats.value_loss += loss.value_loss.item<double>();
      stats.entropy += loss.entropy.item<double>();
      stats.approx_kl += loss.approx_kl.item<double>();
      stats.clip_fraction += loss.clip_fraction.item<double>();
      stats.grad_norm += grad_norm;
      ++updates;
    }
  }
  const double k = static_cast<double>(updates);
  stats.policy_loss /= k;
  stats.value_loss /= k;
  stats.entropy /= k;
  stats.approx_kl /= k;
  stats.clip_fraction /= k;
  stats.grad_norm /= k;
  stats.lr = static_cast<torch::optim::AdamOptions&>(optimizer_->param_groups()[0].options()).lr();
  stats.update_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  stats.samples_per_second = steps * envs / stats.update_seconds;
  return stats;
}

}  // namespace crowdrl::learner
