// Proximal Policy Optimisation (Schulman et al. 2017, clipped objective) for
// the recurrent actor-critic, as CrowdNav++ runs it (pytorch-a2c-ppo-acktr):
// GAE(gamma, lambda) with timeouts treated as terminal, per-update advantage
// normalisation, minibatches by env with whole T-step sequences, clipped policy
// and value losses, gradient-norm clipping, Adam. The ratio is taken against
// the behaviour log-probs carried with the data (stale data in async mode) and
// clamped to ppo.max_ratio before clipping.
#ifndef CROWDRL_LEARNER_PPO_H_
#define CROWDRL_LEARNER_PPO_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "crowdrl/v1/config.pb.h"
#include "learner/flat_adam.h"
#include "learner/return_scaler.h"
#include "learner/update_stats.h"
#include "policy/networks.h"
#include "policy/rollout.h"

namespace crowdrl::learner {

// The rollout format PPO trains on (policy/rollout.h).
using policy::RolloutBatch;

struct Advantages {
  torch::Tensor advantages;  // [T, E]
  torch::Tensor returns;     // [T, E] = advantages + values
};

// GAE: delta_t = r_t + gamma V_{t+1} (1 - done_t) - V_t,
//      A_t = delta_t + gamma lambda (1 - done_t) A_{t+1},
// with V_T = bootstrap_value [E]. A timeout is a done like any other.
Advantages ComputeGae(const torch::Tensor& rewards, const torch::Tensor& values,
                      const torch::Tensor& dones, const torch::Tensor& bootstrap_value,
                      double gamma, double lambda);

struct LossTerms {
  torch::Tensor policy_loss;  // -mean(min(r A, clip(r) A))
  torch::Tensor value_loss;   // 0.5 mean(max((V - R)^2, (V_clip - R)^2))
  torch::Tensor entropy;      // mean entropy
  torch::Tensor total;        // value_coef * value + policy - entropy_coef * entropy
  torch::Tensor approx_kl;    // mean((r - 1) - log r)
  torch::Tensor clip_fraction;  // mean(|r - 1| > clip)
};

// The PPO loss on one minibatch (flat tensors of equal length).
LossTerms ComputePpoLoss(const torch::Tensor& log_probs, const torch::Tensor& old_log_probs,
                         const torch::Tensor& advantages, const torch::Tensor& values,
                         const torch::Tensor& old_values, const torch::Tensor& returns,
                         const torch::Tensor& entropy, const v1::PpoConfig& config);

struct PpoStats : UpdateStats {
  double samples_per_second = 0.0;  // T * E / update wall time
  // A minibatch's loss or gradient norm was not finite: the update was undone
  // (weights and Adam's moments as before it) and `skip_reason` says where.
  bool skipped = false;
  std::string skip_reason;
};

// ppo.update_threads as a thread count: the field when > 0, else every core
// in sync mode (the actors wait for the update) and 1 in async mode (they
// keep stepping on the other cores).
int UpdateThreads(const v1::PpoConfig& config, bool sync_mode);

class PpoLearner {
 public:
  // threads > 1 splits every minibatch by env across that many threads, each
  // with its own copy of the network; their gradients are summed before the
  // optimizer step (the same loss: each shard's loss is weighted by its share
  // of the samples). Deterministic for a given thread count; across counts
  // the update agrees to float rounding (the order of the sums changes).
  PpoLearner(policy::ActorCritic net, const v1::PpoConfig& config, uint64_t seed,
             int threads = 1);

  // One update on the batch: epochs x minibatches gradient steps. All or
  // nothing: if any minibatch's loss or gradient norm is not finite, the
  // weights and the optimizer state are restored to what they were before
  // the update and the stats say `skipped` (weights never become non-finite).
  PpoStats Update(const RolloutBatch& batch);

  // Learning rate for a budget fraction already used (linear decay if on).
  double LearningRate(int64_t env_steps) const;
  void SetLearningRate(double lr);

  // ppo.return_scaling: divides batch->rewards in place by the running
  // standard deviation of the discounted return (learner/return_scaler.h);
  // a no-op when off. Call once per chunk, in the order its env stream
  // produced them, before the chunk joins a batch.
  void ScaleRewards(RolloutBatch* batch, uint64_t stream);
  // Null when return scaling is off.
  ReturnScaler* return_scaler() { return scaler_.has_value() ? &*scaler_ : nullptr; }

  policy::ActorCritic& net() { return net_; }
  int threads() const { return 1 + static_cast<int>(replicas_.size()); }
  torch::optim::Adam& optimizer() { return *optimizer_; }
  at::Generator& generator() { return generator_; }

 private:
  policy::ActorCritic net_;
  v1::PpoConfig config_;
  std::unique_ptr<torch::optim::Adam> optimizer_;
  at::Generator generator_;
  std::optional<ReturnScaler> scaler_;
  std::vector<policy::ActorCritic> replicas_;  // threads - 1 copies of net_
  // net_'s and the replicas' parameters in flat buffers; Adam on net_'s.
  std::unique_ptr<FlatParameters> flat_;
  std::vector<std::unique_ptr<FlatParameters>> replica_flat_;
  std::unique_ptr<FlatAdam> adam_;
};

}  // namespace crowdrl::learner

#endif  // CROWDRL_LEARNER_PPO_H_
