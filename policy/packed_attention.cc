#include "policy/packed_attention.h"

#include <algorithm>
#include <cmath>

#include "policy/raw_kernels.h"

namespace crowdrl::policy {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::tensor_list;

int64_t WeightCount(const std::vector<int64_t>& first, int64_t heads) {
  int64_t total = 0;
  for (size_t g = 0; g + 1 < first.size(); ++g) {
    const int64_t m = first[g + 1] - first[g];
    total += heads * m * m;
  }
  return total;
}

class PackedSelfAttentionFunction : public torch::autograd::Function<PackedSelfAttentionFunction> {
 public:
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& qkv_in,
                               const std::vector<int64_t>& first, int64_t heads) {
    const torch::Tensor qkv = qkv_in.contiguous();
    const int64_t n = qkv.size(0), a = qkv.size(1) / 3;
    torch::Tensor z = torch::empty({n, a}, qkv.options());
    torch::Tensor weights = torch::empty({WeightCount(first, heads)}, qkv.options());
    const float* p = qkv.data_ptr<float>();
    AttendWithinGroups(p, p + a, p + 2 * a, 3 * a, first.data(),
                       static_cast<int64_t>(first.size()) - 1, heads, a / heads,
                       z.data_ptr<float>(), a, weights.data_ptr<float>());
    ctx->save_for_backward({qkv, weights});
    ctx->saved_data["first"] = c10::IValue(c10::List<int64_t>(first));
    ctx->saved_data["heads"] = heads;
    return z;
  }

  // With dz_i given: dw_ij = dz_i . v_j, dv_j += w_ij dz_i,
  // ds_ij = w_ij (dw_ij - sum_j' w_ij' dw_ij'), dq_i += scale sum_j ds_ij k_j,
  // dk_j += scale ds_ij q_i (per head, on its columns).
  static tensor_list backward(AutogradContext* ctx, tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor& qkv = saved[0];
    const torch::Tensor& weights = saved[1];
    const c10::List<int64_t> first_list = ctx->saved_data["first"].toIntList();
    const std::vector<int64_t> first(first_list.begin(), first_list.end());
    const int64_t heads = ctx->saved_data["heads"].toInt();
    const torch::Tensor dz = grads[0].contiguous();
    const int64_t a = qkv.size(1) / 3, hd = a / heads, stride = 3 * a;
    const float scale = 1.0f / std::sqrt(static_cast<float>(hd));
    torch::Tensor dqkv = torch::zeros_like(qkv);
    const float* x = qkv.data_ptr<float>();
    const float* w = weights.data_ptr<float>();
    const float* g = dz.data_ptr<float>();
    float* dx = dqkv.data_ptr<float>();
    std::vector<float> dw;
    for (size_t grp = 0; grp + 1 < first.size(); ++grp) {
      const int64_t r0 = first[grp], m = first[grp + 1] - r0;
      dw.resize(m);
      for (int64_t head = 0; head < heads; ++head) {
        const int64_t off = head * hd;
        for (int64_t i = 0; i < m; ++i, w += m) {
          const float* gi = g + (r0 + i) * a + off;
          float expected = 0.0f;  // sum_j w_ij dw_ij
          for (int64_t j = 0; j < m; ++j) {
            const float* v = x + (r0 + j) * stride + 2 * a + off;
            float* dv = dx + (r0 + j) * stride + 2 * a + off;
            dw[j] = Dot(gi, v, hd);
            for (int64_t c = 0; c < hd; ++c) dv[c] += w[j] * gi[c];
            expected += w[j] * dw[j];
          }
          const float* q = x + (r0 + i) * stride + off;
          float* dq = dx + (r0 + i) * stride + off;
          for (int64_t j = 0; j < m; ++j) {
            const float d = w[j] * (dw[j] - expected) * scale;
            const float* k = x + (r0 + j) * stride + a + off;
            float* dk = dx + (r0 + j) * stride + a + off;
            for (int64_t c = 0; c < hd; ++c) {
              dq[c] += d * k[c];
              dk[c] += d * q[c];
            }
          }
        }
      }
    }
    return {dqkv, torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

void AttendWithinGroups(const float* q, const float* k, const float* v, int64_t in_stride,
                        const int64_t* first, int64_t groups, int64_t heads, int64_t head_dim,
                        float* z, int64_t out_stride, float* weights) {
  thread_local std::vector<float> scratch;
  const float scale = 1.0f / std::sqrt(static_cast<float>(head_dim));
  for (int64_t g = 0; g < groups; ++g) {
    const int64_t r0 = first[g], m = first[g + 1] - r0;
    if (weights == nullptr && static_cast<int64_t>(scratch.size()) < m) scratch.resize(m);
    for (int64_t head = 0; head < heads; ++head) {
      const int64_t off = head * head_dim;
      for (int64_t i = 0; i < m; ++i) {
        float* p = weights != nullptr ? weights : scratch.data();
        const float* qi = q + (r0 + i) * in_stride + off;
        for (int64_t j = 0; j < m; ++j) {
          p[j] = Dot(qi, k + (r0 + j) * in_stride + off, head_dim) * scale;
        }
        SoftmaxInPlace(p, m);
        float* zi = z + (r0 + i) * out_stride + off;
        std::fill_n(zi, head_dim, 0.0f);
        for (int64_t j = 0; j < m; ++j) {
          const float* vj = v + (r0 + j) * in_stride + off;
          for (int64_t c = 0; c < head_dim; ++c) zi[c] += p[j] * vj[c];
        }
        if (weights != nullptr) weights += m;
      }
    }
  }
}

std::vector<int64_t> GroupStarts(const torch::Tensor& sample, int64_t groups) {
  const torch::Tensor s = sample.to(torch::kInt64).contiguous();
  const int64_t* id = s.data_ptr<int64_t>();
  const int64_t n = s.numel();
  std::vector<int64_t> first(groups + 1);
  int64_t r = 0;
  for (int64_t g = 0; g < groups; ++g) {
    first[g] = r;
    while (r < n && id[r] == g) ++r;
  }
  TORCH_CHECK(r == n, "GroupStarts: group ids must be sorted and in [0, groups)");
  first[groups] = n;
  return first;
}

torch::Tensor PackedSelfAttention(const torch::Tensor& qkv, const std::vector<int64_t>& first,
                                  int64_t heads) {
  TORCH_CHECK(qkv.scalar_type() == torch::kFloat32 && qkv.dim() == 2 && qkv.size(1) % 3 == 0,
              "PackedSelfAttention: qkv must be float32 [N, 3A]");
  TORCH_CHECK(heads > 0 && (qkv.size(1) / 3) % heads == 0,
              "PackedSelfAttention: A must be divisible by heads");
  TORCH_CHECK(!first.empty() && first.front() == 0 && first.back() == qkv.size(0) &&
                  std::is_sorted(first.begin(), first.end()),
              "PackedSelfAttention: first must run from 0 to N");
  return PackedSelfAttentionFunction::apply(qkv, first, heads);
}

}  // namespace crowdrl::policy
