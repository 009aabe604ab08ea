// In-process synchronous PPO: an EnvBatch of ppo.num_envs envs, rollouts of
// ppo.num_steps steps with the current policy, one PPO update per rollout.
// This is the on-policy loop of the paper in one process. It collects exactly
// as one distributed actor holding seed stream 0 with ppo.num_envs envs
// (the same RolloutCollector, episode seeds env::ActorSeed and sampling
// seed), so sync mode with one such actor reproduces its updates.
#ifndef CROWDRL_LEARNER_LOCAL_TRAINER_H_
#define CROWDRL_LEARNER_LOCAL_TRAINER_H_

#include <memory>
#include <vector>

#include <torch/torch.h>

#include "absl/status/statusor.h"
#include "crowdrl/v1/config.pb.h"
#include "env/env_batch.h"
#include "learner/checkpoint.h"
#include "learner/ppo.h"

namespace crowdrl::learner {

class LocalTrainer {
 public:
  static absl::StatusOr<std::unique_ptr<LocalTrainer>> Create(const v1::RunConfig& config);

  // Collects one rollout (stochastic actions) with the current weights.
  RolloutBatch Collect();
  // Collect() then a PPO update; advances the counters.
  PpoStats Iterate();

  // Episodes finished since the last call.
  std::vector<env::EpisodeSummary> TakeFinished();
  const TrainingCounters& counters() const { return counters_; }
  PpoLearner& ppo() { return ppo_; }
  const v1::RunConfig& config() const { return config_; }

 private:
  LocalTrainer(const v1::RunConfig& config, policy::ActorCritic net);

  v1::RunConfig config_;
  env::EnvBatch envs_;
  PpoLearner ppo_;
  TrainingCounters counters_;
  policy::RolloutCollector collector_;
  std::vector<env::EpisodeSummary> finished_;
};

}  // namespace crowdrl::learner

#endif  // CROWDRL_LEARNER_LOCAL_TRAINER_H_
