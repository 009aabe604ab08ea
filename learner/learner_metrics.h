// The learner's Prometheus metrics (README "Monitoring" lists them). The
// counters are incremented where their event happens: by the hub (chunks
// read, refused at the door, calls unauthenticated; from gRPC threads, which
// is why those methods are thread-safe) and by the learner loop (chunks used
// or dropped, updates); the gauges are set by the loop after each update and
// about every 100 ms while it waits.
#ifndef CROWDRL_LEARNER_LEARNER_METRICS_H_
#define CROWDRL_LEARNER_LEARNER_METRICS_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "common/metrics.h"
#include "common/mutex.h"
#include "crowdrl/v1/learner.pb.h"
#include "learner/update_stats.h"

namespace crowdrl::learner {

struct UpdateMetrics {
  int64_t policy_version = 0;
  int64_t env_steps = 0;  // added by this update
  UpdateStats stats;
  std::vector<int64_t> lags;  // policy lag of each chunk used
  std::vector<v1::EpisodeOutcome> episodes;
  // Over the last 100 finished episodes.
  double success_rate = 0, collision_rate = 0, timeout_rate = 0;
};

class LearnerMetrics {
 public:
  explicit LearnerMetrics(prometheus::Registry& registry);

  // The learner loop's events.
  void OnUpdate(const UpdateMetrics& m);
  void OnChunkUsed() { chunks_used_.Increment(); }
  void SetGauges(size_t queue_depth, int connected_actors, double checkpoint_age_s);
  void SetPolicyVersion(int64_t version) { policy_version_.Set(static_cast<double>(version)); }

  // Events of any thread (the hub's gRPC handlers and the loop).
  void OnChunkReceived(int64_t bytes);
  // chunks_dropped_total{reason}: refused at the door or dropped by the loop.
  void OnChunksDropped(const std::string& reason, int64_t count = 1);
  void OnUnauthenticated(const std::string& reason);

 private:
  prometheus::Counter& updates_;
  prometheus::Counter& env_steps_;
  prometheus::Gauge& policy_version_;
  prometheus::Gauge &policy_loss_, &value_loss_, &entropy_, &approx_kl_, &clip_fraction_;
  prometheus::Gauge &grad_norm_, &learning_rate_, &explained_variance_;
  prometheus::Histogram& update_duration_;
  prometheus::Gauge& queue_depth_;
  prometheus::Counter &chunks_received_, &bytes_received_, &chunks_used_;
  // One series per reason, made up front for every reason the code knows
  // (a dashboard sees zeros rather than missing series); a reason added
  // later without a list entry gets its series on first use.
  class ByReason {
   public:
    ByReason(prometheus::Family<prometheus::Counter>& family,
             const std::vector<const char*>& known);
    prometheus::Counter& operator[](const std::string& reason) ABSL_LOCKS_EXCLUDED(mu_);

   private:
    prometheus::Family<prometheus::Counter>& family_;
    Mutex mu_;  // lookups come from several threads
    std::map<std::string, prometheus::Counter*> series_ ABSL_GUARDED_BY(mu_);
  };
  ByReason dropped_, unauthenticated_;
  prometheus::Gauge& connected_actors_;
  prometheus::Histogram& policy_lag_;
  std::map<int, prometheus::Counter*> episodes_;  // by EpisodeOutcome::Kind
  prometheus::Histogram& episode_return_;
  prometheus::Gauge &success_rate_, &collision_rate_, &timeout_rate_;
  prometheus::Gauge& checkpoint_age_;
};

}  // namespace crowdrl::learner

#endif  // CROWDRL_LEARNER_LEARNER_METRICS_H_
