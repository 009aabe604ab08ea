// The few kernels shared by the hand-written inference paths — the policy's
// one-step Step (policy/inference_step.cc), GST's batched predictor
// (predictor/gst_inference.cc) — and the GRU recurrence of training
// (policy/gru_sequence.cc): dense layers on raw float buffers through
// LibTorch's addmm, so on the same BLAS as the modules they mirror.
#pragma once

#include <torch/torch.h>

#include <cmath>
#include <cstdint>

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

inline float Sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }

// tanh through expf: glibc's tanhf (expm1f) took ~10 % of an actor's step.
// Absolute error ~1e-7 against std::tanh.
inline float FastTanh(float x) {
  const float e = std::exp(-2.0f * std::fabs(x));
  return std::copysign((1.0f - e) / (1.0f + e), x);
}

}  // namespace crowdrl::policy
