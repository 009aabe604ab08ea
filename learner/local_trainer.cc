#include "learner/local_trainer.h"

#include <cstdio>

#include "config/env_params.h"
#include "env/seeds.h"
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
            ToRewardParams(config.reward()),
            [seed = config.seed()](int env_index, int64_t episode) {
              return env::ActorSeed(seed, /*stream=*/0, env_index, episode);
            }),
      ppo_(net, config.ppo(), config.seed(), UpdateThreads(config.ppo(), /*sync_mode=*/true)),
      collector_(&envs_, net->dims().gru_hidden,
                 policy::SamplingSeed(config.seed(), /*stream=*/0)) {
  envs_.Reset();
}

RolloutBatch LocalTrainer::Collect() {
  policy::RolloutInfo info;
  RolloutBatch batch = collector_.Collect(ppo_.net(), config_.ppo().num_steps(), &info);
  finished_.insert(finished_.end(), info.finished.begin(), info.finished.end());
  return batch;
}

std::vector<env::EpisodeSummary> LocalTrainer::TakeFinished() {
  std::vector<env::EpisodeSummary> out;
  out.swap(finished_);
  return out;
}

PpoStats LocalTrainer::Iterate() {
  ppo_.SetLearningRate(ppo_.LearningRate(counters_.env_steps));
  RolloutBatch batch = Collect();
  ppo_.ScaleRewards(&batch, /*stream=*/0);
  const PpoStats stats = ppo_.Update(batch);
  counters_.env_steps += batch.steps() * batch.envs();  // spent either way: the budget ends
  if (stats.skipped) {
    std::fprintf(stderr, "crowdrl: ERROR: update skipped, weights unchanged: %s\n",
                 stats.skip_reason.c_str());
    return stats;
  }
  counters_.updates += 1;
  counters_.policy_version += 1;
  return stats;
}

}  // namespace crowdrl::learner
