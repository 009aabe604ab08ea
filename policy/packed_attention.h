// Multi-head scaled dot-product self-attention within groups of packed rows:
// the human-human attention of CrowdNav++'s policy, where each sample's
// taking-part human slots (visible, or its dummy slot 0) attend to each other
// and hidden slots are no keys. Rows are packed sample by sample (group g is
// rows first[g] .. first[g + 1]); per group and head, with scale 1/sqrt(d):
//   w_ij = softmax_j(q_i . k_j * scale),  z_i = sum_j w_ij v_j.
// The padded formulation (hidden slots as zero rows, their keys masked to
// -inf, [B * heads, H, d] batched products) is the same function; it ran ~40
// LibTorch ops and their autograd nodes per minibatch step, most of them
// layout copies, where this is one loop each way (docs/performance.md).
#ifndef CROWDRL_POLICY_PACKED_ATTENTION_H_
#define CROWDRL_POLICY_PACKED_ATTENTION_H_

#include <torch/torch.h>

#include <cstdint>
#include <vector>

namespace crowdrl::policy {

// The forward kernel on raw buffers (used by Step and by the autograd
// function). Row r of q, k and v starts at q + r * in_stride (and so on), so
// one [N, 3A] buffer can hold all three; z's rows are out_stride apart and
// each is overwritten with its heads * head_dim values. weights, when not
// null, receives every w_ij: group by group, head by head, row i by row i,
// m_g values each (sum over groups of heads * m_g^2 floats).
void AttendWithinGroups(const float* q, const float* k, const float* v, int64_t in_stride,
                        const int64_t* first, int64_t groups, int64_t heads, int64_t head_dim,
                        float* z, int64_t out_stride, float* weights);

// first [G + 1] of rows sorted by group id (`sample`, nondecreasing int64
// values in [0, groups)): group g is rows first[g] .. first[g + 1].
std::vector<int64_t> GroupStarts(const torch::Tensor& sample, int64_t groups);

// Training's differentiable form: qkv [N, 3A] float32 (q, k, v side by
// side, as MultiheadAttention's input projection gives them), first as from
// GroupStarts (first[G] = N), A divisible by heads. Returns z [N, A];
// differentiable in qkv.
torch::Tensor PackedSelfAttention(const torch::Tensor& qkv, const std::vector<int64_t>& first,
                                  int64_t heads);

}  // namespace crowdrl::policy

#endif  // CROWDRL_POLICY_PACKED_ATTENTION_H_
