// The packed self-attention against the padded formulation it replaced
// (hidden slots as zero rows with -inf key scores, batched per sample and
// head, LibTorch ops differentiated by autograd): the same outputs and the
// same gradients, with groups of 1 to 5 rows.
#include "policy/packed_attention.h"

#include <cmath>
#include <limits>
#include <vector>

#include "gtest/gtest.h"

namespace crowdrl::policy {
namespace {

// Padded reference: group g's rows in slots 0..m_g of a [G, H] layout.
torch::Tensor Reference(const torch::Tensor& qkv, const std::vector<int64_t>& first,
                        int64_t heads) {
  const int64_t groups = static_cast<int64_t>(first.size()) - 1;
  const int64_t a = qkv.size(1) / 3, d = a / heads;
  int64_t h = 0;
  for (int64_t g = 0; g < groups; ++g) h = std::max(h, first[g + 1] - first[g]);
  std::vector<int64_t> slot_of_row;
  torch::Tensor mask = torch::zeros({groups, h});
  for (int64_t g = 0; g < groups; ++g) {
    for (int64_t r = first[g]; r < first[g + 1]; ++r) {
      slot_of_row.push_back(g * h + (r - first[g]));
      mask[g][r - first[g]] = 1.0f;
    }
  }
  const torch::Tensor index = torch::tensor(slot_of_row, torch::kInt64);
  auto padded = [&](int i) {
    return torch::zeros({groups * h, a})
        .index_copy(0, index, qkv.slice(1, i * a, (i + 1) * a))
        .view({groups, h, heads, d})
        .transpose(1, 2);  // [G, heads, H, d]
  };
  const torch::Tensor q = padded(0), k = padded(1), v = padded(2);
  torch::Tensor scores = torch::matmul(q, k.transpose(2, 3)) / std::sqrt(static_cast<double>(d));
  scores = scores.masked_fill(mask.eq(0).view({groups, 1, 1, h}),
                              -std::numeric_limits<float>::infinity());
  return torch::matmul(torch::softmax(scores, -1), v)
      .transpose(1, 2)
      .reshape({groups * h, a})
      .index_select(0, index);
}

const std::vector<int64_t> kFirst = {0, 3, 4, 9, 11, 16};  // groups of 3, 1, 5, 2, 5 rows

TEST(PackedSelfAttentionTest, OutputsMatchThePaddedFormulation) {
  torch::manual_seed(3);
  const torch::Tensor qkv = torch::randn({16, 3 * 8});
  for (int64_t heads : {1, 2, 4}) {
    const torch::Tensor ours = PackedSelfAttention(qkv, kFirst, heads);
    const torch::Tensor ref = Reference(qkv, kFirst, heads);
    ASSERT_EQ(ours.sizes(), ref.sizes());
    EXPECT_TRUE(torch::allclose(ours, ref, 1e-5, 1e-6))
        << heads << " heads: " << (ours - ref).abs().max();
  }
  // A one-row group attends only to itself: z = v.
  const torch::Tensor z = PackedSelfAttention(qkv, kFirst, 2);
  EXPECT_TRUE(torch::allclose(z[3], qkv[3].slice(0, 16, 24)));
}

TEST(PackedSelfAttentionTest, GradientsMatchAutograd) {
  torch::manual_seed(4);
  const torch::Tensor values = 2.0 * torch::randn({16, 3 * 12});
  const torch::Tensor weight = torch::randn({16, 12});  // weighs every output differently
  for (int64_t heads : {1, 3}) {
    const torch::Tensor a = values.clone().requires_grad_();
    const torch::Tensor b = values.clone().requires_grad_();
    (PackedSelfAttention(a, kFirst, heads) * weight).sum().backward();
    (Reference(b, kFirst, heads) * weight).sum().backward();
    ASSERT_TRUE(a.grad().defined());
    EXPECT_TRUE(torch::allclose(a.grad(), b.grad(), 1e-4, 1e-5))
        << heads << " heads: max difference " << (a.grad() - b.grad()).abs().max();
  }
}

TEST(PackedSelfAttentionTest, GroupStartsFromSortedIdsAndBadInputIsRefused) {
  EXPECT_EQ(GroupStarts(torch::tensor({0, 0, 0, 1, 2, 2}, torch::kInt64), 3),
            (std::vector<int64_t>{0, 3, 4, 6}));
  EXPECT_THROW(GroupStarts(torch::tensor({1, 0}, torch::kInt64), 2), c10::Error);
  EXPECT_THROW(GroupStarts(torch::tensor({0, 3}, torch::kInt64), 2), c10::Error);
  EXPECT_THROW(PackedSelfAttention(torch::randn({4, 7}), {0, 4}, 1), c10::Error);
  EXPECT_THROW(PackedSelfAttention(torch::randn({4, 9}), {0, 4}, 2), c10::Error);
  EXPECT_THROW(PackedSelfAttention(torch::randn({4, 6}), {0, 3}, 1), c10::Error);
}

}  // namespace
}  // namespace crowdrl::policy
