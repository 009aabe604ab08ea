#include "learner/return_scaler.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace crowdrl::learner {
namespace {

// A stream not seen in this many Scale calls has gone (its lease ended).
constexpr int64_t kIdleCalls = 1000;

}  // namespace

void RunningMeanStd::Update(const double* x, int64_t n) {
  if (n <= 0) return;
  double batch_mean = 0.0;
  for (int64_t i = 0; i < n; ++i) batch_mean += x[i];
  batch_mean /= static_cast<double>(n);
  double batch_var = 0.0;
  for (int64_t i = 0; i < n; ++i)
    batch_var += (x[i] - batch_mean) * (x[i] - batch_mean);
  batch_var /= static_cast<double>(n);
  const double batch_count = static_cast<double>(n);
  const double delta = batch_mean - mean;
  const double total = count + batch_count;
  const double m2 = var * count + batch_var * batch_count +
                    delta * delta * count * batch_count / total;
  mean += delta * batch_count / total;
  var = m2 / total;
  count = total;
}

void ReturnScaler::Scale(float* rewards, const float* dones, int64_t steps,
                         int64_t envs, uint64_t stream) {
  ++scale_calls_;
  std::vector<StreamReturn*> g(envs);
  for (int64_t e = 0; e < envs; ++e) {
    g[e] = &returns_[{stream, e}];
    g[e]->touched = scale_calls_;
  }
  std::vector<double> values(envs);
  for (int64_t t = 0; t < steps; ++t) {
    float* r = rewards + t * envs;
    const float* d = dones + t * envs;
    for (int64_t e = 0; e < envs; ++e) {
      g[e]->value = gamma_ * g[e]->value + r[e];
      values[e] = g[e]->value;
    }
    stats_.Update(values.data(), envs);
    const double scale = 1.0 / std::sqrt(stats_.var + epsilon_);
    for (int64_t e = 0; e < envs; ++e) {
      r[e] = static_cast<float>(std::clamp(r[e] * scale, -clip_, clip_));
      if (d[e] != 0.0f) g[e]->value = 0.0;
    }
  }
  if (scale_calls_ % kIdleCalls == 0) {
    for (auto it = returns_.begin(); it != returns_.end();) {
      it = scale_calls_ - it->second.touched >= kIdleCalls ? returns_.erase(it)
                                                           : std::next(it);
    }
  }
}

}  // namespace crowdrl::learner
