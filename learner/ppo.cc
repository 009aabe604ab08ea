// PPO: Schulman et al., "Proximal Policy Optimization Algorithms", 2017
// (clipped surrogate, Eq. 7); GAE: Schulman et al. 2016, Eq. 16.
#include "learner/ppo.h"

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/record_function.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <exception>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "policy/matmul.h"

namespace crowdrl::learner {
namespace {

// One shard's loss terms, already weighted by its share of the minibatch.
struct ShardLoss {
  double policy_loss = 0.0, value_loss = 0.0, entropy = 0.0, approx_kl = 0.0,
         clip_fraction = 0.0;
};

// Forward, loss and backward of the envs `idx` of the batch on `net`; the
// loss is scaled by `weight` (the shard's share of the minibatch), so the
// shards' gradients sum to the minibatch's.
ShardLoss ShardForwardBackward(policy::ActorCritic& net, const RolloutBatch& batch,
                               const torch::Tensor& obs, const torch::Tensor& starts,
                               const torch::Tensor& advantages, const torch::Tensor& returns,
                               const torch::Tensor& idx, double weight,
                               const v1::PpoConfig& config) {
  const int64_t steps = batch.steps(), n = idx.size(0), dim = obs.size(2);
  auto take = [&](const torch::Tensor& t) { return t.index_select(1, idx).reshape({steps * n}); };
  policy::ActorCriticOutput out;
  {
    RECORD_USER_SCOPE("ppo.forward");
    out = net->Forward(obs.index_select(1, idx).reshape({steps * n, dim}),
                       batch.hidden0.index_select(0, idx), take(starts));
  }
  LossTerms loss;
  {
    RECORD_USER_SCOPE("ppo.loss");
    const torch::Tensor actions = batch.actions.index_select(1, idx).reshape({steps * n, 2});
    const torch::Tensor log_probs = policy::GaussianLogProb(out.mean, net->log_std(), actions);
    loss = ComputePpoLoss(log_probs, take(batch.log_probs), take(advantages), out.value,
                          take(batch.values), take(returns),
                          policy::GaussianEntropy(net->log_std(), steps * n), config);
  }
  {
    RECORD_USER_SCOPE("ppo.backward");
    (loss.total * weight).backward();
  }
  ShardLoss s;
  s.policy_loss = weight * loss.policy_loss.item<double>();
  s.value_loss = weight * loss.value_loss.item<double>();
  s.entropy = weight * loss.entropy.item<double>();
  s.approx_kl = weight * loss.approx_kl.item<double>();
  s.clip_fraction = weight * loss.clip_fraction.item<double>();
  return s;
}

}  // namespace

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
  // min(exp(x), max_ratio) as exp(min(x, log max_ratio)): the same value, but
  // a huge x (a behaviour log-probability far off) can no longer overflow
  // exp to inf, whose gradient times the clamp's zero would be NaN.
  const torch::Tensor ratio = torch::exp(log_ratio.clamp_max(std::log(c.max_ratio())));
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
  // Diagnostics only; clamped so that they stay finite (exp(80) ~ 5.5e34).
  const torch::Tensor bounded = log_ratio.clamp(-80.0, 80.0);
  const torch::Tensor raw_ratio = torch::exp(bounded);
  l.approx_kl = ((raw_ratio - 1.0) - bounded).mean();
  l.clip_fraction = ((raw_ratio - 1.0).abs() > c.clip_param()).to(torch::kFloat32).mean();
  return l;
}

int UpdateThreads(const v1::PpoConfig& config, bool sync_mode) {
  if (config.update_threads() > 0) return config.update_threads();
  return sync_mode ? static_cast<int>(std::max(1u, std::thread::hardware_concurrency())) : 1;
}

PpoLearner::PpoLearner(policy::ActorCritic net, const v1::PpoConfig& config, uint64_t seed,
                       int threads)
    : net_(std::move(net)),
      config_(config),
      generator_(at::make_generator<at::CPUGeneratorImpl>(seed)) {
  for (int k = 1; k < threads; ++k) {
    replicas_.emplace_back(net_->dims());
    replica_flat_.push_back(std::make_unique<FlatParameters>(replicas_.back()->parameters()));
  }
  flat_ = std::make_unique<FlatParameters>(net_->parameters());
  optimizer_ = std::make_unique<torch::optim::Adam>(
      net_->parameters(), torch::optim::AdamOptions(config_.lr()).eps(config_.adam_eps()));
  adam_ = std::make_unique<FlatAdam>(flat_.get(), optimizer_.get());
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
  const int64_t over = config_.lr_decay_env_steps() > 0 ? config_.lr_decay_env_steps()
                                                        : config_.total_env_steps();
  const double used = std::min(1.0, static_cast<double>(env_steps) / static_cast<double>(over));
  return config_.lr() * (1.0 - used);
}

void PpoLearner::SetLearningRate(double lr) { adam_->set_lr(lr); }

PpoStats PpoLearner::Update(const RolloutBatch& batch) {
  const auto start = std::chrono::steady_clock::now();
  // Whatever a checkpoint load put in place joins the flat buffers.
  adam_->Attach();
  for (auto& replica : replica_flat_) replica->Attach();
  // Weights and Adam state before the update, to undo it if it goes
  // non-finite (a copy of 3x the parameters: ~2 MB for lite).
  const FlatAdam::Snapshot before = adam_->Take();
  const int64_t steps = batch.steps();
  const int64_t envs = batch.envs();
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
      // Shards of the minibatch's envs, one per thread (fewer when n is).
      const std::vector<torch::Tensor> shards =
          idx.chunk(std::min<int64_t>(threads(), n), 0);
      std::vector<ShardLoss> losses(shards.size());
      flat_->grads().zero_();
      std::vector<std::exception_ptr> errors(shards.size());
      // LibTorch's intra-op (OpenMP) thread count is per thread: a new thread
      // starts at the library default, not at what this thread was set to.
      // Helpers use this thread's count, so each shard computes exactly as on
      // the caller (and two update threads do not each fork OpenMP teams).
      const int intra_op_threads = torch::get_num_threads();
      auto work = [&](size_t k) {
        try {
          if (k > 0) torch::set_num_threads(intra_op_threads);
          // ppo.matmul_precision: this thread's products (policy/matmul.h).
          const policy::ScopedBf16Products bf16(config_.matmul_precision() ==
                                                v1::PpoConfig::BF16);
          policy::ActorCritic& net = k == 0 ? net_ : replicas_[k - 1];
          if (k > 0) {
            torch::NoGradGuard no_grad;
            replica_flat_[k - 1]->values().copy_(flat_->values());
            replica_flat_[k - 1]->grads().zero_();
          }
          losses[k] = ShardForwardBackward(
              net, batch, obs, starts, advantages, adv.returns, shards[k],
              static_cast<double>(shards[k].size(0)) / static_cast<double>(n), config_);
        } catch (...) {
          errors[k] = std::current_exception();  // rethrown on this thread below
        }
      };
      std::vector<std::thread> helpers;
      for (size_t k = 1; k < shards.size(); ++k) helpers.emplace_back(work, k);
      work(0);
      for (std::thread& t : helpers) t.join();
      for (const std::exception_ptr& e : errors) {
        if (e) std::rethrow_exception(e);
      }
      double minibatch_loss = 0.0;
      for (const ShardLoss& l : losses) minibatch_loss += l.policy_loss + l.value_loss + l.entropy;
      double grad_norm = 0.0;
      {
        RECORD_USER_SCOPE("ppo.optimizer");
        for (size_t k = 1; k < shards.size(); ++k) {
          flat_->grads().add_(replica_flat_[k - 1]->grads());
        }
        grad_norm = adam_->GradNorm();
        if (!std::isfinite(minibatch_loss) || !std::isfinite(grad_norm)) {
          adam_->Restore(before);
          PpoStats skipped;
          skipped.skipped = true;
          skipped.skip_reason = absl::StrCat("epoch ", epoch, " minibatch ", m, ": loss ",
                                             minibatch_loss, ", gradient norm ", grad_norm);
          skipped.lr = adam_->lr();
          skipped.update_seconds =
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          return skipped;
        }
        adam_->ClipAndStep(grad_norm, config_.max_grad_norm());
      }
      for (const ShardLoss& l : losses) {
        stats.policy_loss += l.policy_loss;
        stats.value_loss += l.value_loss;
        stats.entropy += l.entropy;
        stats.approx_kl += l.approx_kl;
        stats.clip_fraction += l.clip_fraction;
      }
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
  stats.lr = adam_->lr();
  stats.update_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  stats.samples_per_second = steps * envs / stats.update_seconds;
  return stats;
}

}  // namespace crowdrl::learner
