#include "common/metrics.h"

#include <exception>
#include <mutex>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "prometheus/exposer.h"

namespace crowdrl {
namespace {

constexpr int kMetricsThreads = 8;
constexpr int kMetricsRequestTimeoutMs = 5000;

}  // namespace

absl::StatusOr<std::unique_ptr<MetricsServer>> MetricsServer::Start(const std::string& address) {
  const size_t colon = address.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == address.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("--metrics_address must be HOST:PORT, got \"", address, "\""));
  }
  std::unique_ptr<MetricsServer> server(new MetricsServer());
  server->registry_ = std::make_shared<prometheus::Registry>();
  try {
    // civetweb gives each connection a worker thread until it closes or its
    // request times out: with 2 threads and no timeout, two idle TCP
    // connections held every scrape for 30 s. More workers, and a connection
    // that sends no complete request within 5 s is dropped.
    server->exposer_ = std::make_unique<prometheus::Exposer>(std::vector<std::string>{
        "listening_ports", address, "num_threads", std::to_string(kMetricsThreads),
        "request_timeout_ms", std::to_string(kMetricsRequestTimeoutMs)});
  } catch (const std::exception& e) {
    return absl::UnavailableError(
        absl::StrCat("cannot serve metrics on ", address, ": ", e.what()));
  }
  server->exposer_->RegisterCollectable(server->registry_);
  const std::vector<int> ports = server->exposer_->GetListeningPorts();
  server->address_ =
      absl::StrCat(address.substr(0, colon), ":", ports.empty() ? 0 : ports.front());
  return server;
}

// civetweb's stop waits for its threads (about 1.5 s here), which every
// crowdrl process would pay at exit. The endpoint is parked instead, serving
// until the process ends (its socket closes then); the list keeps it
// reachable, so LeakSanitizer does not count it as lost.
MetricsServer::~MetricsServer() {
  static std::mutex mu;
  static auto* parked = new std::vector<std::unique_ptr<prometheus::Exposer>>();
  std::lock_guard<std::mutex> lock(mu);
  parked->push_back(std::move(exposer_));
}

prometheus::Counter& AddCounter(prometheus::Registry& registry, const std::string& name,
                                const std::string& help) {
  return prometheus::BuildCounter().Name(name).Help(help).Register(registry).Add({});
}

prometheus::Gauge& AddGauge(prometheus::Registry& registry, const std::string& name,
                            const std::string& help) {
  return prometheus::BuildGauge().Name(name).Help(help).Register(registry).Add({});
}

prometheus::Histogram& AddHistogram(prometheus::Registry& registry, const std::string& name,
                                    const std::string& help,
                                    const prometheus::Histogram::BucketBoundaries& buckets) {
  return prometheus::BuildHistogram().Name(name).Help(help).Register(registry).Add({}, buckets);
}

}  // namespace crowdrl
