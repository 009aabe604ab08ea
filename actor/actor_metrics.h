// The actor's Prometheus metrics (docs/metrics.md): registered once, updated
// once per chunk, per ack and per session. Every label value (outcome, reward
// term, loss reason) is exported at 0 from the start, so rates and alerts see
// each one before it first happens.
#ifndef CROWDRL_ACTOR_ACTOR_METRICS_H_
#define CROWDRL_ACTOR_ACTOR_METRICS_H_

#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "common/mutex.h"
#include "crowdrl/v1/learner.pb.h"
#include "env/reward.h"

namespace crowdrl::actor {

// What one collected chunk reports.
struct ChunkReport {
  int64_t env_steps = 0;                        // steps x envs
  const std::vector<double>* env_step_seconds;  // each step of all K envs
  const std::vector<double>* inference_seconds; // each batched inference
  env::RewardTerms term_sums;
  double risk_sum = 0.0;  // C(sigma) summed over steps x envs
};

class ActorMetrics {
 public:
  explicit ActorMetrics(prometheus::Registry& registry);

  void RecordChunk(const v1::TrajectoryChunk& chunk, const ChunkReport& report);
  void RecordResent(int n) { chunks_resent_.Increment(n); }
  void RecordAccepted() { chunks_accepted_.Increment(); }
  void RecordLost(const std::string& reason, int n = 1);
  void RecordReconnect() { reconnects_.Increment(); }
  void SetPolicyVersion(int64_t version) { policy_version_.Set(static_cast<double>(version)); }

 private:
  prometheus::Counter& env_steps_;
  prometheus::Histogram& env_step_duration_;
  prometheus::Histogram& inference_duration_;
  prometheus::Gauge& policy_version_;
  prometheus::Counter& reconnects_;
  prometheus::Counter& chunks_sent_;
  prometheus::Counter& chunks_resent_;
  prometheus::Counter& chunks_accepted_;
  prometheus::Gauge& risk_mean_;
  prometheus::Family<prometheus::Counter>& chunks_lost_family_;
  Mutex lost_mu_;  // a learner may send a reason not seen before
  std::map<std::string, prometheus::Counter*> chunks_lost_ ABSL_GUARDED_BY(lost_mu_);
  std::map<v1::EpisodeOutcome::Kind, prometheus::Counter*> episodes_;
  std::array<prometheus::Gauge*, env::kNumRewardTerms> reward_terms_{};  // kRewardTermNames
};

}  // namespace crowdrl::actor

#endif  // CROWDRL_ACTOR_ACTOR_METRICS_H_
