// The recurrent half of a GRU over T steps as one autograd node.
//
// RunGru used to build the recurrence from ~13 LibTorch ops per step, ~25
// more in the backward pass: at the small batches of a PPO minibatch (8 envs)
// their dispatch and autograd bookkeeping, not arithmetic, was most of an
// update (docs/performance.md). Here the forward pass runs one matrix
// product per step plus a plain loop for the gates, and the backward pass is
// written out (back-propagation through time): one product per step for the
// state's gradient, and the weight gradients as two products over all steps.
// PyTorch's GRU equations and gate order (r, z, n):
//   h  = h_prev * keep_t                 (keep 0 zeroes the state: new episode)
//   gh = h W_hh^T + b_hh
//   r  = sigmoid(gi_r + gh_r),  z = sigmoid(gi_z + gh_z)
//   n  = tanh(gi_n + r * gh_n)
//   h' = n + z (h - n)
// gi = x W_ih^T + b_ih is computed outside, for all steps in one product.
// Float32, CPU, contiguous; matches the op-by-op formulation to rounding
// (tests/policy/gru_sequence_test.cc checks values and every gradient).
#ifndef CROWDRL_POLICY_GRU_SEQUENCE_H_
#define CROWDRL_POLICY_GRU_SEQUENCE_H_

#include <torch/torch.h>

namespace crowdrl::policy {

// gi [T, B, 3G], h0 [B, G], keep [T, B] (1 - starts), w_hh [3G, G],
// b_hh [3G]. Returns the states after every step, [T, B, G]; differentiable
// in gi, h0, w_hh and b_hh.
torch::Tensor GruRecurrence(const torch::Tensor& gi, const torch::Tensor& h0,
                            const torch::Tensor& keep,
                            const torch::Tensor& w_hh,
                            const torch::Tensor& b_hh);

}  // namespace crowdrl::policy

#endif  // CROWDRL_POLICY_GRU_SEQUENCE_H_
