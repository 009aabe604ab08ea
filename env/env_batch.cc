#include "env/env_batch.h"

#include <algorithm>

#include "env/seeds.h"

namespace crowdrl::env {

EnvBatch::EnvBatch(int num_envs, const EnvParams& params,
                   const RewardParams& reward, SeedFn seed_fn, uint32_t run_seed)
    : seed_fn_(std::move(seed_fn)), obs_size_(CrowdEnv::ObservationSize(params)) {
  if (!seed_fn_) {
    seed_fn_ = [num_envs, run_seed](int env_index, int64_t episode) {
      return TrainingSeed(env_index, num_envs, episode, run_seed);
    };
  }
  envs_.reserve(num_envs);
  for (int i = 0; i < num_envs; ++i) envs_.emplace_back(params, reward);
  episode_counter_.assign(num_envs, 0);
  observations_.assign(static_cast<size_t>(num_envs) * obs_size_, 0.0f);
  rewards_.assign(num_envs, 0.0f);
  dones_.assign(num_envs, 0);
  results_.assign(num_envs, StepResult{});
}

void EnvBatch::ResetEnv(int i) {
  envs_[i].Reset(seed_fn_(i, episode_counter_[i]));
  episode_counter_[i] += 1;
  const std::vector<float>& obs = envs_[i].observation();
  std::copy(obs.begin(), obs.end(),
            observations_.begin() + static_cast<size_t>(i) * obs_size_);
}

void EnvBatch::Reset() {
  std::fill(episode_counter_.begin(), episode_counter_.end(), 0);
  finished_.clear();
  for (int i = 0; i < size(); ++i) ResetEnv(i);
}

void EnvBatch::Step(const double* actions) {
  for (int i = 0; i < size(); ++i) {
    CrowdEnv& env = envs_[i];
    results_[i] = env.Step({actions[2 * i], actions[2 * i + 1]});
    rewards_[i] = static_cast<float>(results_[i].reward);
    dones_[i] = results_[i].done;
    if (results_[i].done) {
      finished_.push_back(env.episode());
      ResetEnv(i);
    } else {
      const std::vector<float>& obs = env.observation();
      std::copy(obs.begin(), obs.end(),
                observations_.begin() + static_cast<size_t>(i) * obs_size_);
    }
  }
}

std::vector<EpisodeSummary> EnvBatch::TakeFinished() {
  std::vector<EpisodeSummary> out;
  out.swap(finished_);
  return out;
}

}  // namespace crowdrl::env
