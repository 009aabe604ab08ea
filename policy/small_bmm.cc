#include "policy/small_bmm.h"

#include "Eigen/Core"
#include "env/check.h"

namespace crowdrl::policy {
namespace {

using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// out[i] = op(a[i]) op(b[i]) with op = transpose where asked.
torch::Tensor Kernel(const torch::Tensor& a_in, const torch::Tensor& b_in, bool ta, bool tb) {
  const torch::Tensor a = a_in.contiguous(), b = b_in.contiguous();
  CROWDRL_CHECK(a.dim() == 3 && b.dim() == 3 && a.size(0) == b.size(0), "SmallBmm: shapes");
  CROWDRL_CHECK(a.scalar_type() == torch::kFloat32 && b.scalar_type() == torch::kFloat32,
                "SmallBmm: float32 only");
  const int64_t batch = a.size(0);
  const int64_t ar = a.size(1), ac = a.size(2), br = b.size(1), bc = b.size(2);
  const int64_t m = ta ? ac : ar, k = ta ? ar : ac;
  const int64_t n = tb ? br : bc;
  CROWDRL_CHECK((tb ? bc : br) == k, "SmallBmm: inner sizes differ");
  torch::Tensor out = torch::empty({batch, m, n}, a.options());
  const float* pa = a.data_ptr<float>();
  const float* pb = b.data_ptr<float>();
  float* po = out.data_ptr<float>();
  for (int64_t i = 0; i < batch; ++i) {
    const Eigen::Map<const RowMat> A(pa + i * ar * ac, ar, ac);
    const Eigen::Map<const RowMat> B(pb + i * br * bc, br, bc);
    Eigen::Map<RowMat> C(po + i * m * n, m, n);
    if (!ta && !tb) {
      C.noalias() = A * B;
    } else if (!ta && tb) {
      C.noalias() = A * B.transpose();
    } else if (ta && !tb) {
      C.noalias() = A.transpose() * B;
    } else {
      C.noalias() = A.transpose() * B.transpose();
    }
  }
  return out;
}

class SmallBmmFunction : public torch::autograd::Function<SmallBmmFunction> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& a,
                               const torch::Tensor& b, bool transpose_b) {
    ctx->save_for_backward({a, b});
    ctx->saved_data["transpose_b"] = transpose_b;
    return Kernel(a, b, false, transpose_b);
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor& a = saved[0];
    const torch::Tensor& b = saved[1];
    const torch::Tensor& g = grads[0];
    torch::Tensor da, db;
    if (!ctx->saved_data["transpose_b"].toBool()) {  // C = A B
      da = Kernel(g, b, false, true);                 // G B^T
      db = Kernel(a, g, true, false);                 // A^T G
    } else {                                          // C = A B^T
      da = Kernel(g, b, false, false);                // G B
      db = Kernel(g, a, true, false);                 // G^T A
    }
    return {da, db, torch::Tensor()};
  }
};

}  // namespace

torch::Tensor SmallBmm(const torch::Tensor& a, const torch::Tensor& b, bool transpose_b) {
  return SmallBmmFunction::apply(a, b, transpose_b);
}

}  // namespace crowdrl::policy
