// EnvBatch: K CrowdEnvs stepped together with auto-reset, the unit an actor
// runs. Observations are one contiguous [K, ObservationSize] float buffer.
// Episode seeds come from a pure function of (env index, episode counter),
// so the same function gives byte-identical observations and rewards.
// With env.predictor gst the envs defer their predictions and the batch asks
// the model once per Reset()/Step() for all of them (the same numbers as one
// call per env, up to the model's float arithmetic in a larger batch).
#ifndef CROWDRL_ENV_ENV_BATCH_H_
#define CROWDRL_ENV_ENV_BATCH_H_

#include <cstdint>
#include <functional>
#include <vector>

#include "Eigen/Core"
#include "env/crowd_env.h"

namespace crowdrl::env {

class EnvBatch {
 public:
  using SeedFn = std::function<uint32_t(int env_index, int64_t episode)>;

  // Default seeds: TrainingSeed(env_index, num_envs, episode, run_seed).
  EnvBatch(int num_envs, const EnvParams& params, const RewardParams& reward,
           SeedFn seed_fn = nullptr, uint32_t run_seed = 0);

  int size() const { return static_cast<int>(envs_.size()); }
  int observation_size() const { return obs_size_; }

  // Resets every env to its first episode.
  void Reset();
  // Steps env i with actions[2i], actions[2i+1] (m/s). An env whose episode
  // ends is reset at once: its observation row is the new episode's first,
  // its reward and done flag are those of the finished step.
  void Step(const double* actions);

  const std::vector<float>& observations() const { return observations_; }
  const std::vector<float>& rewards() const { return rewards_; }
  const std::vector<uint8_t>& dones() const { return dones_; }
  const std::vector<StepResult>& results() const { return results_; }
  const CrowdEnv& env(int i) const { return envs_[i]; }
  // Episodes finished since the last call, in the order they ended.
  std::vector<EpisodeSummary> TakeFinished();

 private:
  void ResetEnv(int i);
  // One batched model call for every env awaiting predictions, then their
  // observation rows.
  void PredictPending();
  void CopyObservation(int i);

  SeedFn seed_fn_;
  int obs_size_;
  std::vector<CrowdEnv> envs_;
  std::vector<int64_t> episode_counter_;
  std::vector<float> observations_;
  std::vector<float> rewards_;
  std::vector<uint8_t> dones_;
  std::vector<StepResult> results_;
  std::vector<EpisodeSummary> finished_;
  TrajectoryPredictorPtr predictor_;     // gst only
  std::vector<int> pending_;             // envs awaiting predictions
  std::vector<float> batch_positions_;   // [B][T][H][2]
  std::vector<uint8_t> batch_valid_;     // [B][T][H]
  std::vector<float> batch_predictions_;  // [B][H][K][2]
};

}  // namespace crowdrl::env

#endif  // CROWDRL_ENV_ENV_BATCH_H_
