#include "env/env_batch.h"

#include <algorithm>
#include <string>

#include "env/check.h"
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
  if (params.predictor == Predictor::kGst && num_envs > 0) {
    absl::StatusOr<TrajectoryPredictorPtr> model = PredictorFor(params);
    CROWDRL_CHECK(model.ok(), std::string(model.status().message()).c_str());
    predictor_ = *std::move(model);
    for (CrowdEnv& env : envs_) env.set_defer_predictions(true);
  }
  episode_counter_.assign(num_envs, 0);
  observations_.assign(static_cast<size_t>(num_envs) * obs_size_, 0.0f);
  rewards_.assign(num_envs, 0.0f);
  dones_.assign(num_envs, 0);
  results_.assign(num_envs, StepResult{});
}

void EnvBatch::CopyObservation(int i) {
  const std::vector<float>& obs = envs_[i].observation();
  std::copy(obs.begin(), obs.end(),
            observations_.begin() + static_cast<size_t>(i) * obs_size_);
}

void EnvBatch::ResetEnv(int i) {
  envs_[i].Reset(seed_fn_(i, episode_counter_[i]));
  episode_counter_[i] += 1;
  CopyObservation(i);
}

void EnvBatch::PredictPending() {
  pending_.clear();
  for (int i = 0; i < size(); ++i) {
    if (envs_[i].awaiting_predictions()) pending_.push_back(i);
  }
  if (pending_.empty()) return;
  const CrowdEnv& first = envs_[pending_[0]];
  const int humans = first.params().human_num;
  const size_t frames = first.history_positions().size();
  const size_t flags = first.history_valid().size();
  const size_t outputs = static_cast<size_t>(humans) * first.params().predict_steps * 2;
  const int batch = static_cast<int>(pending_.size());
  batch_positions_.resize(batch * frames);
  batch_valid_.resize(batch * flags);
  batch_predictions_.resize(batch * outputs);
  for (int b = 0; b < batch; ++b) {
    const CrowdEnv& env = envs_[pending_[b]];
    std::copy(env.history_positions().begin(), env.history_positions().end(),
              batch_positions_.begin() + b * frames);
    std::copy(env.history_valid().begin(), env.history_valid().end(),
              batch_valid_.begin() + b * flags);
  }
  predictor_->Predict(batch, humans, batch_positions_.data(), batch_valid_.data(),
                      batch_predictions_.data());
  for (int b = 0; b < batch; ++b) {
    envs_[pending_[b]].SetPredictions(batch_predictions_.data() + b * outputs);
    CopyObservation(pending_[b]);
  }
}

void EnvBatch::Reset() {
  std::fill(episode_counter_.begin(), episode_counter_.end(), 0);
  finished_.clear();
  for (int i = 0; i < size(); ++i) ResetEnv(i);
  if (predictor_) PredictPending();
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
      CopyObservation(i);
    }
  }
  if (predictor_) PredictPending();
}

std::vector<EpisodeSummary> EnvBatch::TakeFinished() {
  std::vector<EpisodeSummary> out;
  out.swap(finished_);
  return out;
}

}  // namespace crowdrl::env
