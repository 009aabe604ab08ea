// Batched products of many small matrices, with autograd. LibTorch's CPU bmm
// (without MKL) dispatches one select + GEMM per matrix, which made the
// self-attention of a PPO minibatch (hundreds of 20x16 matrices) the largest
// cost of an update; this runs the whole batch in one Eigen loop.
#ifndef CROWDRL_POLICY_SMALL_BMM_H_
#define CROWDRL_POLICY_SMALL_BMM_H_

#include <torch/torch.h>

namespace crowdrl::policy {

// a [N, m, k] x b [N, k, n] -> [N, m, n]; with transpose_b, b is [N, n, k]
// and the product is a x b^T. float32; differentiable in a and b.
torch::Tensor SmallBmm(const torch::Tensor& a, const torch::Tensor& b, bool transpose_b = false);

}  // namespace crowdrl::policy

#endif  // CROWDRL_POLICY_SMALL_BMM_H_
