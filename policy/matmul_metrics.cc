#include "policy/matmul_metrics.h"

#include "common/metrics.h"

namespace crowdrl::policy {
namespace {

prometheus::Family<prometheus::Counter>& Products(prometheus::Registry& r) {
  return prometheus::BuildCounter()
      .Name("crowdrl_matmul_products_total")
      .Help("Float matrix products (sgemm calls) of this process, by the kernels that ran them")
      .Register(r);
}

void Advance(prometheus::Counter& counter, int64_t now, int64_t before) {
  if (now > before) counter.Increment(static_cast<double>(now - before));
}

}  // namespace

MatmulMetrics::MatmulMetrics(prometheus::Registry& r)
    : onednn_f32_(Products(r).Add({{"kernel", "onednn_f32"}})),
      onednn_bf16_(Products(r).Add({{"kernel", "onednn_bf16"}})),
      openblas_(Products(r).Add({{"kernel", "openblas"}})),
      fallbacks_(AddCounter(r, "crowdrl_matmul_fallbacks_total",
                            "Matrix products meant for oneDNN (or for bf16) that ran elsewhere")) {
  Sync();
}

void MatmulMetrics::Sync() {
  const MatmulCounters now = GetMatmulCounters();
  Advance(onednn_f32_, now.onednn_f32, synced_.onednn_f32);
  Advance(onednn_bf16_, now.onednn_bf16, synced_.onednn_bf16);
  Advance(openblas_, now.openblas, synced_.openblas);
  Advance(fallbacks_, now.fallbacks, synced_.fallbacks);
  synced_ = now;
}

}  // namespace crowdrl::policy
