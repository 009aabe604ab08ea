// The few kernels shared by the hand-written inference paths — the policy's
// one-step Step (policy/inference_step.cc), GST's batched predictor
// (predictor/gst_inference.cc) — and the hand-written autograd nodes of
// training (policy/gru_sequence.cc, policy/packed_attention.cc): dense layers
// on raw float buffers through LibTorch's addmm, so on the same BLAS as the
// modules they mirror, and the scalar functions.
#pragma once

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace crowdrl::policy {

// y [rows, out] = x [rows, in] · w + bias, for w [in, out] (contiguous, or a
// transposed view such as a Linear's weight.t()) and bias [out]. x and y are
// caller-owned row-major buffers; rows == 0 does nothing.
inline void AffineRows(const torch::Tensor& w, const torch::Tensor& bias, const float* x,
                       int64_t rows, float* y) {
  if (rows == 0) return;
  const torch::Tensor in =
      torch::from_blob(const_cast<float*>(x), {rows, w.size(0)}, torch::kFloat32);
  torch::Tensor out = torch::from_blob(y, {rows, w.size(1)}, torch::kFloat32);
  torch::addmm_out(out, bias, in, w);
}

// sum_c a[c] * b[c], summed in order.
inline float Dot(const float* a, const float* b, int64_t n) {
  float s = 0.0f;
  for (int64_t c = 0; c < n; ++c) s += a[c] * b[c];
  return s;
}

inline float Sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }

// tanh through expf: glibc's tanhf (expm1f) took ~10 % of an actor's step.
// Absolute error ~1e-7 against std::tanh.
inline float FastTanh(float x) {
  const float e = std::exp(-2.0f * std::fabs(x));
  return std::copysign((1.0f - e) / (1.0f + e), x);
}

// p[0..n) <- softmax(p[0..n)), the maximum subtracted first.
inline void SoftmaxInPlace(float* p, int64_t n) {
  float top = -std::numeric_limits<float>::infinity();
  for (int64_t j = 0; j < n; ++j) top = std::max(top, p[j]);
  float sum = 0.0f;
  for (int64_t j = 0; j < n; ++j) {
    p[j] = std::exp(p[j] - top);
    sum += p[j];
  }
  for (int64_t j = 0; j < n; ++j) p[j] /= sum;
}

}  // namespace crowdrl::policy
