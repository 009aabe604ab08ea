// What one PPO update reports: its losses and diagnostics. Torch-free, so
// that the metrics and the run directory (crowdrl_learner_service) take the
// update's numbers as they are instead of copying them field by field.
#ifndef CROWDRL_LEARNER_UPDATE_STATS_H_
#define CROWDRL_LEARNER_UPDATE_STATS_H_

namespace crowdrl::learner {

struct UpdateStats {
  double policy_loss = 0.0;
  double value_loss = 0.0;
  double entropy = 0.0;
  double approx_kl = 0.0;
  double clip_fraction = 0.0;
  double grad_norm = 0.0;  // before clipping, mean over minibatches
  double explained_variance = 0.0;
  double lr = 0.0;
  double update_seconds = 0.0;
};

}  // namespace crowdrl::learner

#endif  // CROWDRL_LEARNER_UPDATE_STATS_H_
