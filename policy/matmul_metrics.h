// The matrix products' Prometheus series (docs/metrics.md), the same in every
// process that exports metrics: crowdrl_matmul_products_total{kernel} (one
// series each for onednn_f32, onednn_bf16 and openblas) and
// crowdrl_matmul_fallbacks_total (products that were meant for oneDNN, or
// for bf16, and ran elsewhere; policy/matmul.h). Sync() copies what
// policy::GetMatmulCounters() counted since the last call.
#ifndef CROWDRL_POLICY_MATMUL_METRICS_H_
#define CROWDRL_POLICY_MATMUL_METRICS_H_

#include <prometheus/counter.h>
#include <prometheus/registry.h>

#include "policy/matmul.h"

namespace crowdrl::policy {

class MatmulMetrics {
 public:
  explicit MatmulMetrics(prometheus::Registry& registry);
  // Not thread-safe: one thread (the loop that owns the metrics) calls it.
  void Sync();

 private:
  prometheus::Counter &onednn_f32_, &onednn_bf16_, &openblas_, &fallbacks_;
  MatmulCounters synced_;
};

}  // namespace crowdrl::policy

#endif  // CROWDRL_POLICY_MATMUL_METRICS_H_
