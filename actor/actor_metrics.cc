#include "actor/actor_metrics.h"

#include "actor/chunk_outbox.h"
#include "common/episode_kinds.h"
#include "common/metrics.h"
#include "common/protocol.h"

namespace crowdrl::actor {
namespace {

const std::vector<double> kStepBuckets = {0.0001, 0.0002, 0.0005, 0.001, 0.002,
                                          0.005,  0.01,   0.02,   0.05};

}  // namespace

ActorMetrics::ActorMetrics(prometheus::Registry& r)
    : env_steps_(AddCounter(r, "crowdrl_actor_env_steps_total", "Env steps stepped")),
      env_step_duration_(AddHistogram(r, "crowdrl_actor_env_step_duration_seconds",
                                      "Wall time of one step of all K envs", kStepBuckets)),
      inference_duration_(AddHistogram(r, "crowdrl_actor_inference_duration_seconds",
                                       "Wall time of one batched policy inference for K envs",
                                       kStepBuckets)),
      policy_version_(AddGauge(r, "crowdrl_actor_policy_version", "Version of the weights acting")),
      reconnects_(AddCounter(r, "crowdrl_actor_reconnects_total",
                             "Sessions after the first (re-registrations)")),
      chunks_sent_(AddCounter(r, "crowdrl_actor_chunks_sent_total", "Chunks sent the first time")),
      chunks_resent_(AddCounter(r, "crowdrl_actor_chunks_resent_total",
                                "Chunks sent again after a reconnect")),
      chunks_accepted_(AddCounter(r, "crowdrl_actor_chunks_accepted_total",
                                  "Chunks the learner used for training")),
      risk_mean_(AddGauge(r, "crowdrl_actor_risk_mean",
                          "Mean risk field C(sigma) per env step over the last chunk")),
      chunks_lost_family_(prometheus::BuildCounter()
                              .Name("crowdrl_actor_chunks_lost_total")
                              .Help("Chunks refused or undeliverable, by reason")
                              .Register(r)) {
  auto& episodes = prometheus::BuildCounter()
                       .Name("crowdrl_actor_episodes_total")
                       .Help("Finished episodes, by outcome")
                       .Register(r);
  for (v1::EpisodeOutcome::Kind kind : kEpisodeKinds) {
    episodes_[kind] = &episodes.Add({{"outcome", EpisodeKindLabel(kind)}});
  }
  auto& terms = prometheus::BuildGauge()
                    .Name("crowdrl_actor_reward_by_term")
                    .Help("Running sum of each reward term over all env steps (reward units)")
                    .Register(r);
  for (int i = 0; i < env::kNumRewardTerms; ++i) {
    reward_terms_[i] = &terms.Add({{"term", env::kRewardTermNames[i]}});
  }
  MutexLock lock(&lost_mu_);
  for (const char* reason : kChunkRefusalReasons) {
    chunks_lost_[reason] = &chunks_lost_family_.Add({{"reason", reason}});
  }
  for (const char* reason : kActorLossReasons) {
    chunks_lost_[reason] = &chunks_lost_family_.Add({{"reason", reason}});
  }
}

void ActorMetrics::RecordChunk(const v1::TrajectoryChunk& chunk, const ChunkReport& report) {
  env_steps_.Increment(static_cast<double>(report.env_steps));
  for (double s : *report.env_step_seconds) env_step_duration_.Observe(s);
  for (double s : *report.inference_seconds) inference_duration_.Observe(s);
  for (const v1::EpisodeOutcome& e : chunk.episodes()) {
    const auto it = episodes_.find(e.kind());
    if (it != episodes_.end()) it->second->Increment();
  }
  const std::array<double, env::kNumRewardTerms> terms = report.term_sums.values();
  for (int i = 0; i < env::kNumRewardTerms; ++i) reward_terms_[i]->Increment(terms[i]);
  if (report.env_steps > 0) risk_mean_.Set(report.risk_sum / static_cast<double>(report.env_steps));
  chunks_sent_.Increment();
}

void ActorMetrics::RecordLost(const std::string& reason, int n) {
  MutexLock lock(&lost_mu_);
  auto it = chunks_lost_.find(reason);
  // The outbox maps every reason into the known set; "other" is the guard.
  if (it == chunks_lost_.end()) it = chunks_lost_.find("other");
  it->second->Increment(n);
}

}  // namespace crowdrl::actor
