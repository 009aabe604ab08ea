// The learned trajectory predictor of env.predictor "gst": a CPU-sized
// Gumbel Social Transformer (Huang et al., RA-L 2021, as CrowdNav++ trains
// it in gst_updated/), docs/predictor.md. Per observed frame t and human i:
//
//   node  x_ti = p_ti - p_(t-1)i           (displacement; 0 without a
//                                           previous position)
//   edge  e_tij = [x_tj, x_ti, p_ti - p_tj]  (neighbour j, target i)
//   edge selector: logits_tij = Linear(ReLU(LayerNorm(Linear(6, De) e_tij)))
//     per edge head, j over the humans seen at t plus a ghost (a learned
//     logit: "attend to no one"); a Gumbel-softmax sample per head (soft,
//     temperature tau, while training; the arg max at inference) picks one
//     neighbour; adj_tij = the sum over heads
//   node encoder: h = Linear(2, D) x, pre-norm multi-head attention of each
//     target over the neighbours its heads picked (and the ghost, a zero
//     vector), weights softmax(q.k/sqrt(d) + log adj), residual, feed-forward
//   temporal: an LSTM over the T frames (inputs masked where unseen)
//   readout: Linear(L, 5K) -> per future step a bivariate Gaussian over the
//     displacement (mu_x, mu_y, exp -> s_x, s_y, tanh -> rho); positions are
//     p_T + cumulative sums of the means.
// Trained by the negative log-likelihood of the true displacements
// (predictor/training.h).
#ifndef CROWDRL_PREDICTOR_GST_MODEL_H_
#define CROWDRL_PREDICTOR_GST_MODEL_H_

#include <torch/torch.h>

namespace crowdrl::predictor {

struct GstDims {
  int history = 8;       // T observed frames
  int horizon = 5;       // K future steps
  int embed = 32;        // D node embedding
  int node_heads = 4;    // attention heads of the node encoder
  int edge_heads = 4;    // neighbours picked per target (Gumbel heads)
  int edge_hidden = 16;  // edge-selector width
  int feedforward = 64;
  int lstm_hidden = 32;  // L
};

// A batch of windows: B samples (frames of one env) of H humans.
struct GstInput {
  torch::Tensor positions;  // [B, T, H, 2] float, absolute (m)
  torch::Tensor valid;      // [B, T, H] float, 1 = seen on the current track
};

struct GstOutput {
  torch::Tensor mu;     // [B, K, H, 2] displacement means (m per step)
  torch::Tensor sigma;  // [B, K, H, 2] standard deviations (> 0)
  torch::Tensor rho;    // [B, K, H] correlation in (-1, 1)
  torch::Tensor present;  // [B, H] 1 = valid at the newest frame (predicted)
  // p_T + cumsum(mu): [B, K, H, 2] absolute predicted positions.
  torch::Tensor positions;
};

class GstNetImpl : public torch::nn::Module {
 public:
  explicit GstNetImpl(const GstDims& dims);
  // tau: Gumbel-softmax temperature; hard: arg max edges without noise (the
  // deterministic inference mode). Training: hard = false, tau > 0.
  GstOutput forward(const GstInput& input, double tau, bool hard);
  const GstDims& dims() const { return dims_; }
  // Inference (hard) normally attends over the E picked keys only; dense
  // runs the training path's masked softmax over all keys with one-hot
  // picks instead (the same function; for tests).
  void set_dense_inference(bool dense) { dense_inference_ = dense; }

 private:
  GstDims dims_;
  bool dense_inference_ = false;
  torch::nn::Linear edge_neighbor_{nullptr}, edge_target_{nullptr}, edge_rel_{nullptr};
  torch::nn::LayerNorm edge_norm_{nullptr};
  torch::nn::Linear edge_logits_{nullptr};
  torch::Tensor ghost_logit_;  // [edge_heads]
  torch::nn::Linear node_embed_{nullptr};
  torch::nn::LayerNorm attn_norm_{nullptr}, ff_norm_{nullptr};
  torch::nn::Linear q_{nullptr}, k_{nullptr}, v_{nullptr}, out_{nullptr};
  torch::nn::Linear ff1_{nullptr}, ff2_{nullptr};
  torch::nn::LSTM lstm_{nullptr};
  torch::nn::Linear readout_{nullptr};
};
TORCH_MODULE(GstNet);

// LayerNorm over the last dimension of a_i + b_j for every pair (i, j):
// a [..., I, n], b [..., J, n] -> [..., I, J, n], the same numbers as
// torch::layer_norm(a.unsqueeze(-2) + b.unsqueeze(-3), {n}, weight, bias)
// without normalising each of the I*J rows on its own (the edge selector's
// largest cost at inference).
torch::Tensor SeparableLayerNorm(const torch::Tensor& a, const torch::Tensor& b,
                                 const torch::Tensor& weight, const torch::Tensor& bias,
                                 double eps = 1e-5);

// Negative log-likelihood of `target` displacements [B, K, H, 2] under the
// output's Gaussians, averaged over the entries where mask [B, K, H] is 1
// (and the human is present); 0 when none is.
torch::Tensor GaussianNll(const GstOutput& out, const torch::Tensor& target,
                          const torch::Tensor& mask);

}  // namespace crowdrl::predictor

#endif  // CROWDRL_PREDICTOR_GST_MODEL_H_
