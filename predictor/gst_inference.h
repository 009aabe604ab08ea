// GstNet's inference forward (arg-max edges, Gaussian means) computed
// directly: the edge selector fused over the neighbour pairs (no [pairs, De]
// tensors), the node encoder over the seen (frame, human) rows only, the
// LSTM over the humans seen at the newest frame only, and the dense layers
// as a handful of matrix products on preallocated buffers. The same function
// as GstNetImpl::forward(input, tau, /*hard=*/true) up to float rounding
// (tests/predictor/gst_test.cc compares them); LibTorch's op-by-op forward
// spends most of an actor-sized call (8 envs, 20 humans) dispatching ~700
// small ops (docs/predictor.md, "Cost").
#ifndef CROWDRL_PREDICTOR_GST_INFERENCE_H_
#define CROWDRL_PREDICTOR_GST_INFERENCE_H_

#include <torch/torch.h>

#include <cstdint>

#include "predictor/gst_model.h"

namespace crowdrl::predictor {

class GstInference {
 public:
  // Copies the weights of `net` (not referenced afterwards).
  explicit GstInference(GstNetImpl& net);

  const GstDims& dims() const { return dims_; }

  // positions [batch][T][width][2] (m), valid [batch][T][width] (0 = unseen)
  // -> out [batch][K][width][2]: absolute predicted positions of the columns
  // seen at the newest frame, 0 for the others (as the module's
  // `positions` output). Thread-safe: many threads may call it at once.
  void Predict(int batch, int width, const float* positions, const uint8_t* valid,
               float* out) const;

 private:
  GstDims dims_;
  // Linear layers as [in, out] matrices (x W^T = x * this) and bias vectors.
  struct Dense {
    torch::Tensor wt;    // [in, out], contiguous
    torch::Tensor bias;  // [out]
  };
  static Dense MakeDense(const torch::Tensor& weight, const torch::Tensor& bias);
  // out [rows, out] = in [rows, in] * wt + bias (LibTorch's addmm on the buffers).
  static void Apply(const Dense& layer, const float* in, int64_t rows, float* out);

  // Edge selector: per human input projections (2 -> De) and the pair head.
  std::vector<float> w_target_, w_neighbor_, b_neighbor_, w_rel_;  // [De][2], [De]
  std::vector<float> edge_gamma_, edge_beta_;                      // [De]
  std::vector<float> w_logits_, b_logits_;                         // [E][De], [E]
  std::vector<float> ghost_logit_;                                 // [E]
  // Node encoder.
  std::vector<float> w_embed_, b_embed_;  // [D][2], [D]
  std::vector<float> attn_gamma_, attn_beta_, ff_gamma_, ff_beta_;
  Dense qkv_, out_, ff1_, ff2_;
  // Temporal and readout.
  Dense lstm_input_;             // W_ih with b_ih + b_hh
  torch::Tensor lstm_hidden_wt_;  // W_hh^T [L, 4L]
  Dense readout_;
};

}  // namespace crowdrl::predictor

#endif  // CROWDRL_PREDICTOR_GST_INFERENCE_H_
