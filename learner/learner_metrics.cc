#include "learner/learner_metrics.h"

#include <iterator>

#include "common/episode_kinds.h"
#include "common/protocol.h"

namespace crowdrl::learner {
namespace {

prometheus::Family<prometheus::Counter>& CounterFamily(prometheus::Registry& r,
                                                        const std::string& name,
                                                        const std::string& help) {
  return prometheus::BuildCounter().Name(name).Help(help).Register(r);
}

}  // namespace

LearnerMetrics::LearnerMetrics(prometheus::Registry& r)
    : updates_(AddCounter(r, "crowdrl_learner_updates_total", "PPO updates done")),
      env_steps_(AddCounter(r, "crowdrl_learner_env_steps_total",
                            "Env steps consumed by PPO updates")),
      policy_version_(AddGauge(r, "crowdrl_learner_policy_version",
                               "Version of the weights the learner publishes")),
      policy_loss_(AddGauge(r, "crowdrl_learner_policy_loss", "PPO clipped policy loss, last update")),
      value_loss_(AddGauge(r, "crowdrl_learner_value_loss", "PPO value loss, last update")),
      entropy_(AddGauge(r, "crowdrl_learner_entropy", "Policy entropy (nats), last update")),
      approx_kl_(AddGauge(r, "crowdrl_learner_approx_kl",
                          "Approximate KL(old || new), last update")),
      clip_fraction_(AddGauge(r, "crowdrl_learner_clip_fraction",
                              "Fraction of clipped ratios, last update")),
      grad_norm_(AddGauge(r, "crowdrl_learner_grad_norm",
                          "Gradient norm before clipping, mean over the last update")),
      learning_rate_(AddGauge(r, "crowdrl_learner_learning_rate", "Adam learning rate")),
      explained_variance_(AddGauge(r, "crowdrl_learner_explained_variance",
                                   "Explained variance of the value function, last update")),
      update_duration_(AddHistogram(r, "crowdrl_learner_update_duration_seconds",
                                    "Wall time of one PPO update",
                                    {0.05, 0.1, 0.2, 0.3, 0.5, 1, 2, 5, 10, 30})),
      queue_depth_(AddGauge(r, "crowdrl_learner_queue_depth", "Chunks in the ingestion queue")),
      chunks_received_(AddCounter(r, "crowdrl_learner_chunks_received_total",
                                  "Trajectory chunks read from actors")),
      bytes_received_(AddCounter(r, "crowdrl_learner_received_bytes_total",
                                 "Serialized bytes of the chunks read")),
      chunks_used_(AddCounter(r, "crowdrl_learner_chunks_used_total",
                              "Chunks accepted into a training batch")),
      dropped_(CounterFamily(r, "crowdrl_learner_chunks_dropped_total",
                             "Chunks refused or dropped, by reason"),
               {std::begin(kChunkRefusalReasons), std::end(kChunkRefusalReasons)}),
      unauthenticated_(CounterFamily(r, "crowdrl_learner_unauthenticated_total",
                                     "Calls refused for their credentials, by reason"),
                       {std::begin(kAuthFailureReasons), std::end(kAuthFailureReasons)}),
      connected_actors_(AddGauge(r, "crowdrl_learner_connected_actors",
                                 "Open trajectory streams")),
      policy_lag_(AddHistogram(r, "crowdrl_learner_policy_lag",
                               "Versions between a used chunk's weights and the learner's",
                               {0, 1, 2, 3, 5, 10})),
      episode_return_(AddHistogram(r, "crowdrl_learner_episode_return",
                                   "Return of finished training episodes",
                                   {-40, -30, -20, -10, -5, 0, 5, 10, 15, 20})),
      success_rate_(AddGauge(r, "crowdrl_learner_success_rate",
                             "Success rate of the last 100 training episodes")),
      collision_rate_(AddGauge(r, "crowdrl_learner_collision_rate",
                               "Collision rate of the last 100 training episodes")),
      timeout_rate_(AddGauge(r, "crowdrl_learner_timeout_rate",
                             "Timeout rate of the last 100 training episodes")),
      checkpoint_age_(AddGauge(r, "crowdrl_learner_checkpoint_age_seconds",
                               "Seconds since the last checkpoint (or since start)")) {
  auto& episodes = CounterFamily(r, "crowdrl_learner_episodes_total",
                                 "Finished training episodes, by outcome");
  for (v1::EpisodeOutcome::Kind kind : kEpisodeKinds) {
    episodes_[kind] = &episodes.Add({{"outcome", EpisodeKindLabel(kind)}});
  }
}

void LearnerMetrics::OnUpdate(const UpdateMetrics& m) {
  updates_.Increment();
  env_steps_.Increment(static_cast<double>(m.env_steps));
  policy_version_.Set(static_cast<double>(m.policy_version));
  policy_loss_.Set(m.stats.policy_loss);
  value_loss_.Set(m.stats.value_loss);
  entropy_.Set(m.stats.entropy);
  approx_kl_.Set(m.stats.approx_kl);
  clip_fraction_.Set(m.stats.clip_fraction);
  grad_norm_.Set(m.stats.grad_norm);
  learning_rate_.Set(m.stats.lr);
  explained_variance_.Set(m.stats.explained_variance);
  update_duration_.Observe(m.stats.update_seconds);
  for (int64_t lag : m.lags) policy_lag_.Observe(static_cast<double>(lag));
  for (const v1::EpisodeOutcome& e : m.episodes) {
    const auto it = episodes_.find(e.kind());
    if (it != episodes_.end()) it->second->Increment();
    episode_return_.Observe(e.episode_return());
  }
  success_rate_.Set(m.success_rate);
  collision_rate_.Set(m.collision_rate);
  timeout_rate_.Set(m.timeout_rate);
}

void LearnerMetrics::SetGauges(size_t queue_depth, int connected_actors,
                               double checkpoint_age_s) {
  queue_depth_.Set(static_cast<double>(queue_depth));
  connected_actors_.Set(connected_actors);
  checkpoint_age_.Set(checkpoint_age_s);
}

void LearnerMetrics::OnChunkReceived(int64_t bytes) {
  chunks_received_.Increment();
  bytes_received_.Increment(static_cast<double>(bytes));
}

void LearnerMetrics::OnChunksDropped(const std::string& reason, int64_t count) {
  dropped_[reason].Increment(static_cast<double>(count));
}

void LearnerMetrics::OnUnauthenticated(const std::string& reason) {
  unauthenticated_[reason].Increment();
}

LearnerMetrics::ByReason::ByReason(prometheus::Family<prometheus::Counter>& family,
                                   const std::vector<const char*>& known)
    : family_(family) {
  for (const char* reason : known) (*this)[reason];
}

prometheus::Counter& LearnerMetrics::ByReason::operator[](const std::string& reason) {
  MutexLock lock(&mu_);
  auto it = series_.find(reason);
  if (it == series_.end()) it = series_.emplace(reason, &family_.Add({{"reason", reason}})).first;
  return *it->second;
}

}  // namespace crowdrl::learner
