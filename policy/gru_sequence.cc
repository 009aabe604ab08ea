#include "policy/gru_sequence.h"

#include <cmath>

#include "policy/raw_kernels.h"

namespace crowdrl::policy {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::tensor_list;

class GruRecurrenceFunction
    : public torch::autograd::Function<GruRecurrenceFunction> {
 public:
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& gi_in,
                               const torch::Tensor& h0_in,
                               const torch::Tensor& keep_in,
                               const torch::Tensor& w_hh,
                               const torch::Tensor& b_hh) {
    const torch::Tensor gi = gi_in.contiguous();
    const torch::Tensor h0 = h0_in.contiguous();
    const torch::Tensor keep = keep_in.contiguous();
    const int64_t steps = gi.size(0), batch = gi.size(1), g = h0.size(1);
    const torch::Tensor out = torch::empty({steps, batch, g}, gi.options());
    // Saved for backward: the masked input state, the gates and gh_n.
    const torch::Tensor hs = torch::empty({steps, batch, g}, gi.options());
    const torch::Tensor gates =
        torch::empty({steps, batch, 4 * g}, gi.options());
    torch::Tensor gh = torch::empty({batch, 3 * g}, gi.options());
    const torch::Tensor w_t = w_hh.t();
    for (int64_t t = 0; t < steps; ++t) {
      const float* prev = (t == 0 ? h0 : out[t - 1]).data_ptr<float>();
      const float* k = keep.data_ptr<float>() + t * batch;
      float* h = hs.data_ptr<float>() + t * batch * g;
      for (int64_t b = 0; b < batch; ++b) {
        for (int64_t j = 0; j < g; ++j) h[b * g + j] = prev[b * g + j] * k[b];
      }
      torch::addmm_out(gh, b_hh, hs[t], w_t);  // h W_hh^T + b_hh
      const float* ghp = gh.data_ptr<float>();
      const float* gip = gi.data_ptr<float>() + t * batch * 3 * g;
      float* gate = gates.data_ptr<float>() + t * batch * 4 * g;
      float* o = out.data_ptr<float>() + t * batch * g;
      for (int64_t b = 0; b < batch; ++b) {
        const float* gib = gip + b * 3 * g;
        const float* ghb = ghp + b * 3 * g;
        float* gb = gate + b * 4 * g;  // r, z, n, gh_n
        for (int64_t j = 0; j < g; ++j) {
          const float r = Sigmoid(gib[j] + ghb[j]);
          const float z = Sigmoid(gib[g + j] + ghb[g + j]);
          const float n = std::tanh(gib[2 * g + j] + r * ghb[2 * g + j]);
          const float hv = h[b * g + j];
          o[b * g + j] = n + z * (hv - n);
          gb[j] = r;
          gb[g + j] = z;
          gb[2 * g + j] = n;
          gb[3 * g + j] = ghb[2 * g + j];
        }
      }
    }
    ctx->save_for_backward({hs, gates, keep, w_hh});
    return out;
  }

  static tensor_list backward(AutogradContext* ctx, tensor_list grad_outputs) {
    const tensor_list saved = ctx->get_saved_variables();
    const torch::Tensor& hs = saved[0];
    const torch::Tensor& gates = saved[1];
    const torch::Tensor& keep = saved[2];
    const torch::Tensor& w_hh = saved[3];
    const torch::Tensor d_out = grad_outputs[0].contiguous();
    const int64_t steps = hs.size(0), batch = hs.size(1), g = hs.size(2);
    // d(gi) per step equals d(gh) but for the n gate (r scales gh_n).
    const torch::Tensor d_gi =
        torch::empty({steps, batch, 3 * g}, hs.options());
    const torch::Tensor d_gh =
        torch::empty({steps, batch, 3 * g}, hs.options());
    torch::Tensor carry =
        torch::zeros({batch, g}, hs.options());  // dL/d(h' of step t)
    torch::Tensor d_h = torch::empty({batch, g}, hs.options());
    for (int64_t t = steps - 1; t >= 0; --t) {
      const float* dout = d_out.data_ptr<float>() + t * batch * g;
      const float* h = hs.data_ptr<float>() + t * batch * g;
      const float* gate = gates.data_ptr<float>() + t * batch * 4 * g;
      float* dgi = d_gi.data_ptr<float>() + t * batch * 3 * g;
      float* dgh = d_gh.data_ptr<float>() + t * batch * 3 * g;
      float* c = carry.data_ptr<float>();
      float* dh = d_h.data_ptr<float>();
      for (int64_t b = 0; b < batch; ++b) {
        const float* gb = gate + b * 4 * g;
        for (int64_t j = 0; j < g; ++j) {
          const int64_t i = b * g + j;
          const float r = gb[j], z = gb[g + j], n = gb[2 * g + j],
                      ghn = gb[3 * g + j];
          const float dnew = dout[i] + c[i];
          const float dn = dnew * (1.0f - z);
          const float dz = dnew * (h[i] - n);
          const float dan = dn * (1.0f - n * n);
          const float dr = dan * ghn;
          const float daz = dz * z * (1.0f - z);
          const float dar = dr * r * (1.0f - r);
          float* dgib = dgi + b * 3 * g;
          float* dghb = dgh + b * 3 * g;
          dgib[j] = dar;
          dgib[g + j] = daz;
          dgib[2 * g + j] = dan;
          dghb[j] = dar;
          dghb[g + j] = daz;
          dghb[2 * g + j] = dan * r;
          dh[i] = dnew * z;  // the direct path; the product below adds the rest
        }
      }
      d_h.addmm_(d_gh[t], w_hh);  // + d(gh) W_hh
      // Through the mask into the previous step's output (or h0).
      const float* k = keep.data_ptr<float>() + t * batch;
      for (int64_t b = 0; b < batch; ++b) {
        for (int64_t j = 0; j < g; ++j) c[b * g + j] = dh[b * g + j] * k[b];
      }
    }
    const torch::Tensor flat_dgh = d_gh.view({steps * batch, 3 * g});
    const torch::Tensor d_w =
        torch::mm(flat_dgh.t(), hs.view({steps * batch, g}));
    const torch::Tensor d_b = flat_dgh.sum(0);
    return {d_gi, carry, torch::Tensor(), d_w, d_b};
  }
};

}  // namespace

torch::Tensor GruRecurrence(const torch::Tensor& gi, const torch::Tensor& h0,
                            const torch::Tensor& keep,
                            const torch::Tensor& w_hh,
                            const torch::Tensor& b_hh) {
  TORCH_CHECK(gi.scalar_type() == torch::kFloat32 &&
                  h0.scalar_type() == torch::kFloat32,
              "GruRecurrence: float32 only");
  TORCH_CHECK(gi.dim() == 3 && h0.dim() == 2 && keep.dim() == 2 &&
                  gi.size(1) == h0.size(0) && gi.size(2) == 3 * h0.size(1) &&
                  keep.size(0) == gi.size(0) && keep.size(1) == gi.size(1),
              "GruRecurrence: shapes gi [T, B, 3G], h0 [B, G], keep [T, B]");
  return GruRecurrenceFunction::apply(gi, h0, keep.to(torch::kFloat32), w_hh,
                                      b_hh);
}

}  // namespace crowdrl::policy
