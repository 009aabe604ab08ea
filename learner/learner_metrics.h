// The learner's Prometheus metrics (README "Monitoring" lists them). Updated
// by the learner loop after each update and about every 100 ms from the
// hub's counters; never by the gRPC handlers.
#ifndef CROWDRL_LEARNER_LEARNER_METRICS_H_
#define CROWDRL_LEARNER_LEARNER_METRICS_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "common/metrics.h"
#include "crowdrl/v1/learner.pb.h"
#include "learner/hub.h"

namespace crowdrl::learner {

struct UpdateMetrics {
  int64_t policy_version = 0;
  int64_t env_steps = 0;  // added by this update
  double policy_loss = 0, value_loss = 0, entropy = 0, approx_kl = 0, clip_fraction = 0;
  double grad_norm = 0, learning_rate = 0, explained_variance = 0, update_seconds = 0;
  std::vector<int64_t> lags;  // policy lag of each chunk used
  std::vector<v1::EpisodeOutcome> episodes;
  // Over the last 100 finished episodes.
  double success_rate = 0, collision_rate = 0, timeout_rate = 0;
};

class LearnerMetrics {
 public:
  explicit LearnerMetrics(prometheus::Registry& registry);

  void OnUpdate(const UpdateMetrics& m);
  // Copies the hub's and the loop's counters (monotonic: only increases are
  // added) and the gauges.
  void Sync(const HubCounters& hub, size_t queue_depth,
            const std::map<std::string, int64_t>& loop_dropped, int64_t chunks_used,
            double checkpoint_age_s);
  void SetPolicyVersion(int64_t version) { policy_version_.Set(static_cast<double>(version)); }

 private:
  prometheus::Counter& updates_;
  prometheus::Counter& env_steps_;
  prometheus::Gauge& policy_version_;
  prometheus::Gauge &policy_loss_, &value_loss_, &entropy_, &approx_kl_, &clip_fraction_;
  prometheus::Gauge &grad_norm_, &learning_rate_, &explained_variance_;
  prometheus::Histogram& update_duration_;
  prometheus::Gauge& queue_depth_;
  prometheus::Counter &chunks_received_, &bytes_received_, &chunks_used_;
  prometheus::Family<prometheus::Counter>& dropped_family_;
  std::map<std::string, prometheus::Counter*> dropped_;
  prometheus::Family<prometheus::Counter>& unauthenticated_family_;
  std::map<std::string, prometheus::Counter*> unauthenticated_;
  prometheus::Gauge& connected_actors_;
  prometheus::Histogram& policy_lag_;
  std::map<int, prometheus::Counter*> episodes_;  // by EpisodeOutcome::Kind
  prometheus::Histogram& episode_return_;
  prometheus::Gauge &success_rate_, &collision_rate_, &timeout_rate_;
  prometheus::Gauge& checkpoint_age_;
  // Last values copied from the monotonic sources.
  int64_t seen_received_ = 0, seen_bytes_ = 0, seen_used_ = 0;
  std::map<std::string, int64_t> seen_dropped_, seen_unauthenticated_;
};

}  // namespace crowdrl::learner

#endif  // CROWDRL_LEARNER_LEARNER_METRICS_H_
