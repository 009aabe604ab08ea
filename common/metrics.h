// One Prometheus endpoint per process (prometheus-cpp): a registry and an
// HTTP exposer serving it at /metrics. Metric objects are created once and
// kept by reference; the processes update them once per chunk or update,
// never per env step.
#ifndef CROWDRL_COMMON_METRICS_H_
#define CROWDRL_COMMON_METRICS_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "prometheus/counter.h"
#include "prometheus/gauge.h"
#include "prometheus/histogram.h"
#include "prometheus/registry.h"

namespace prometheus {
class Exposer;
}  // namespace prometheus

namespace crowdrl {

class MetricsServer {
 public:
  // Serves the registry on HOST:PORT (port 0 picks a free one).
  // UNAVAILABLE when the address cannot be bound.
  static absl::StatusOr<std::unique_ptr<MetricsServer>> Start(const std::string& address);
  // Leaves the HTTP endpoint serving until the process exits (see .cc).
  ~MetricsServer();

  prometheus::Registry& registry() { return *registry_; }
  // HOST:PORT actually bound.
  const std::string& address() const { return address_; }

 private:
  MetricsServer() = default;
  std::shared_ptr<prometheus::Registry> registry_;
  std::unique_ptr<prometheus::Exposer> exposer_;
  std::string address_;
};

// Builders for the one-metric families crowdrl uses (no labels).
prometheus::Counter& AddCounter(prometheus::Registry& registry, const std::string& name,
                                const std::string& help);
prometheus::Gauge& AddGauge(prometheus::Registry& registry, const std::string& name,
                            const std::string& help);
prometheus::Histogram& AddHistogram(prometheus::Registry& registry, const std::string& name,
                                    const std::string& help,
                                    const prometheus::Histogram::BucketBoundaries& buckets);

}  // namespace crowdrl

#endif  // CROWDRL_COMMON_METRICS_H_
