#include "learner/learner_metrics.h"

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
      dropped_family_(CounterFamily(r, "crowdrl_learner_chunks_dropped_total",
                                    "Chunks refused or dropped, by reason")),
      unauthenticated_family_(CounterFamily(r, "crowdrl_learner_unauthenticated_total",
                                            "Calls refused for their credentials, by reason")),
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
  for (const char* reason : kChunkRefusalReasons) {
    dropped_[reason] = &dropped_family_.Add({{"reason", reason}});
  }
  for (const char* reason : kAuthFailureReasons) {
    unauthenticated_[reason] = &unauthenticated_family_.Add({{"reason", reason}});
  }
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
  policy_loss_.Set(m.policy_loss);
  value_loss_.Set(m.value_loss);
  entropy_.Set(m.entropy);
  approx_kl_.Set(m.approx_kl);
  clip_fraction_.Set(m.clip_fraction);
  grad_norm_.Set(m.grad_norm);
  learning_rate_.Set(m.learning_rate);
  explained_variance_.Set(m.explained_variance);
  update_duration_.Observe(m.update_seconds);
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

void LearnerMetrics::Sync(const HubCounters& hub, size_t queue_depth,
                          const std::map<std::string, int64_t>& loop_dropped,
                          int64_t chunks_used, double checkpoint_age_s) {
  auto add = [](prometheus::Counter& c, int64_t now, int64_t* seen) {
    if (now > *seen) c.Increment(static_cast<double>(now - *seen));
    *seen = now;
  };
  add(chunks_received_, hub.chunks_received, &seen_received_);
  add(bytes_received_, hub.bytes_received, &seen_bytes_);
  add(chunks_used_, chunks_used, &seen_used_);
  std::map<std::string, int64_t> dropped = hub.rejected_by_reason;
  for (const auto& [reason, count] : loop_dropped) dropped[reason] += count;
  for (const auto& [reason, count] : dropped) {
    auto it = dropped_.find(reason);
    if (it == dropped_.end()) {
      it = dropped_.emplace(reason, &dropped_family_.Add({{"reason", reason}})).first;
    }
    add(*it->second, count, &seen_dropped_[reason]);
  }
  for (const auto& [reason, count] : hub.unauthenticated_by_reason) {
    auto it = unauthenticated_.find(reason);
    if (it == unauthenticated_.end()) {
      it = unauthenticated_.emplace(reason, &unauthenticated_family_.Add({{"reason", reason}}))
               .first;
    }
    add(*it->second, count, &seen_unauthenticated_[reason]);
  }
  queue_depth_.Set(static_cast<double>(queue_depth));
  connected_actors_.Set(hub.bound_streams);
  checkpoint_age_.Set(checkpoint_age_s);
}

}  // namespace crowdrl::learner
