#include "predictor/gst_model.h"

#include <cmath>
#include <vector>

#include "policy/small_bmm.h"

namespace crowdrl::predictor {
namespace {

constexpr double kMaskedLogit = -1e9;
constexpr double kLogEps = 1e-10;
constexpr double kMaxRho = 0.95;  // keeps log(1 - rho^2) finite

}  // namespace

torch::Tensor SeparableLayerNorm(const torch::Tensor& a, const torch::Tensor& b,
                                 const torch::Tensor& weight, const torch::Tensor& bias,
                                 double eps) {
  const int64_t n = a.size(-1), rows_a = a.size(-2), rows_b = b.size(-2);
  // LayerNorm(a_i + b_j): the mean is mean(a_i) + mean(b_j); with a~, b~ the
  // centred rows the variance is var(a_i) + var(b_j) + 2 a~_i . b~_j / n.
  const torch::Tensor ca = a - a.mean(-1, /*keepdim=*/true);
  const torch::Tensor cb = b - b.mean(-1, /*keepdim=*/true);
  const torch::Tensor var_a = (ca * ca).mean(-1);  // [..., i]
  const torch::Tensor var_b = (cb * cb).mean(-1);  // [..., j]
  std::vector<int64_t> shape(a.sizes().begin(), a.sizes().end() - 1);  // [..., I]
  shape.push_back(rows_b);
  const torch::Tensor cross =
      policy::SmallBmm(ca.reshape({-1, rows_a, n}), cb.reshape({-1, rows_b, n}),
                       /*transpose_b=*/true)
          .view(shape);
  const torch::Tensor inv_std =
      torch::rsqrt(var_a.unsqueeze(-1) + var_b.unsqueeze(-2) + (2.0 / n) * cross + eps);
  // weight * (a~_i + b~_j) * inv_std_ij + bias, one pass over [..., i, j, n].
  return torch::addcmul(bias, (ca * weight).unsqueeze(-2) + (cb * weight).unsqueeze(-3),
                        inv_std.unsqueeze(-1));
}

GstNetImpl::GstNetImpl(const GstDims& dims) : dims_(dims) {
  const int d = dims.embed, de = dims.edge_hidden, e = dims.edge_heads;
  // Linear(6, De) on [x_j, x_i, p_i - p_j], split by its three inputs so that
  // each is applied per human and the pairs only add (H^2 additions, not H^2
  // products).
  edge_neighbor_ = register_module("edge_neighbor", torch::nn::Linear(2, de));
  edge_target_ = register_module(
      "edge_target", torch::nn::Linear(torch::nn::LinearOptions(2, de).bias(false)));
  edge_rel_ = register_module(
      "edge_rel", torch::nn::Linear(torch::nn::LinearOptions(2, de).bias(false)));
  edge_norm_ = register_module("edge_norm", torch::nn::LayerNorm(
                                                torch::nn::LayerNormOptions({de})));
  edge_logits_ = register_module("edge_logits", torch::nn::Linear(de, e));
  ghost_logit_ = register_parameter("ghost_logit", torch::zeros({e}));
  node_embed_ = register_module("node_embed", torch::nn::Linear(2, d));
  attn_norm_ = register_module("attn_norm",
                               torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
  q_ = register_module("q", torch::nn::Linear(d, d));
  k_ = register_module("k", torch::nn::Linear(d, d));
  v_ = register_module("v", torch::nn::Linear(d, d));
  out_ = register_module("out", torch::nn::Linear(d, d));
  ff_norm_ = register_module("ff_norm",
                             torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
  ff1_ = register_module("ff1", torch::nn::Linear(d, dims.feedforward));
  ff2_ = register_module("ff2", torch::nn::Linear(dims.feedforward, d));
  lstm_ = register_module("lstm", torch::nn::LSTM(torch::nn::LSTMOptions(d, dims.lstm_hidden)));
  readout_ = register_module("readout", torch::nn::Linear(dims.lstm_hidden, 5 * dims.horizon));
}

GstOutput GstNetImpl::forward(const GstInput& input, double tau, bool hard) {
  const int64_t b = input.positions.size(0), t = input.positions.size(1);
  const int64_t h = input.positions.size(2);
  const int64_t e = dims_.edge_heads, d = dims_.embed, heads = dims_.node_heads;
  const int64_t dh = d / heads;
  const torch::Tensor valid = input.valid;                      // [B, T, H]
  const torch::Tensor pos = input.positions * valid.unsqueeze(-1);  // unseen: 0

  // Displacements; zero where the previous frame is unknown.
  const torch::Tensor prev_pos = torch::cat({pos.narrow(1, 0, 1), pos.narrow(1, 0, t - 1)}, 1);
  const torch::Tensor prev_valid =
      torch::cat({torch::zeros_like(valid.narrow(1, 0, 1)), valid.narrow(1, 0, t - 1)}, 1);
  const torch::Tensor disp = (pos - prev_pos) * (valid * prev_valid).unsqueeze(-1);

  // Edge selector: logits [B, T, H (target), E, H + 1 (neighbours, ghost)].
  const torch::Tensor rel = edge_rel_(pos);  // W p, so that W (p_i - p_j) = rel_i - rel_j
  const torch::Tensor target_part = edge_target_(disp) + rel;     // [B, T, H, De]
  const torch::Tensor neighbor_part = edge_neighbor_(disp) - rel;  // [B, T, H, De]
  const torch::Tensor edges = torch::relu(
      SeparableLayerNorm(target_part, neighbor_part, edge_norm_->weight, edge_norm_->bias));
  torch::Tensor logits = edge_logits_(edges).permute({0, 1, 2, 4, 3});  // [B, T, i, E, j]
  const torch::Tensor pair = (valid.unsqueeze(3) * valid.unsqueeze(2)).unsqueeze(3);  // [B,T,i,1,j]
  logits = logits.masked_fill(pair == 0, kMaskedLogit);
  logits = torch::cat({logits, ghost_logit_.view({1, 1, 1, e, 1}).expand({b, t, h, e, 1})}, -1);
  // Node encoder: each target attends over the neighbours its heads picked.
  torch::Tensor x = node_embed_(disp);  // [B, T, H, D]
  const torch::Tensor xn = attn_norm_(x) * valid.unsqueeze(-1);
  const torch::Tensor keys_in = torch::cat({xn, torch::zeros({b, t, 1, d})}, 2);  // ghost = 0
  const torch::Tensor q = q_(xn);       // [B, T, H, D]
  const torch::Tensor k = k_(keys_in);  // [B, T, H + 1, D]
  const torch::Tensor v = v_(keys_in);
  const double scale = 1.0 / std::sqrt(static_cast<double>(dh));
  torch::Tensor attended;
  if (hard && !dense_inference_) {
    // The picks as indices: attention over the E picked keys (a neighbour
    // picked twice counts twice, as adj = 2 does below), no dense softmax.
    const torch::Tensor picks = logits.argmax(-1);  // [B, T, i, E] in [0, H]
    const torch::Tensor rows =
        (torch::arange(b * t, picks.options()) * (h + 1)).view({b, t, 1, 1});
    const torch::Tensor flat = (picks + rows).reshape({-1});
    const torch::Tensor k_sel = k.reshape({-1, d}).index_select(0, flat).view({b, t, h, e, heads, dh});
    const torch::Tensor v_sel = v.reshape({-1, d}).index_select(0, flat).view({b, t, h, e, heads, dh});
    const torch::Tensor scores =
        (q.view({b, t, h, 1, heads, dh}) * k_sel).sum(-1) * scale;  // [B, T, i, E, heads]
    attended = (torch::softmax(scores, 3).unsqueeze(-1) * v_sel).sum(3).reshape({b, t, h, d});
  } else {
    torch::Tensor sample;
    if (hard) {
      sample = torch::one_hot(logits.argmax(-1), h + 1).to(torch::kFloat);
    } else {
      const torch::Tensor u = torch::rand_like(logits);
      const torch::Tensor gumbel = -torch::log(-torch::log(u + kLogEps) + kLogEps);
      sample = torch::softmax((logits + gumbel) / tau, -1);
    }
    const torch::Tensor adj = sample.sum(3);  // [B, T, i, H + 1], soft counts
    // Heads as a batch dimension of contiguous [B*T*heads, rows, dh] blocks
    // for SmallBmm (LibTorch's CPU bmm without MKL runs one GEMM per block).
    const auto split_heads = [&](const torch::Tensor& x, int64_t rows) {
      return x.view({b * t, rows, heads, dh}).transpose(1, 2).reshape({b * t * heads, rows, dh});
    };
    // softmax(q.k / sqrt(dh) + log adj): exp(s) weighted by the (soft) count.
    const torch::Tensor log_adj =
        torch::log(adj + kLogEps).view({b * t, 1, h, h + 1}).expand({b * t, heads, h, h + 1})
            .reshape({b * t * heads, h, h + 1});
    const torch::Tensor scores =
        policy::SmallBmm(split_heads(q, h), split_heads(k, h + 1), /*transpose_b=*/true) * scale +
        log_adj;
    attended = policy::SmallBmm(torch::softmax(scores, -1), split_heads(v, h + 1))
                   .view({b * t, heads, h, dh})
                   .transpose(1, 2)
                   .reshape({b, t, h, d});
  }
  x = x + out_(attended);
  x = x + ff2_(torch::relu(ff1_(ff_norm_(x))));
  x = x * valid.unsqueeze(-1);

  // Temporal: an LSTM over the frames of each (sample, human).
  const torch::Tensor sequence = x.permute({1, 0, 2, 3}).reshape({t, b * h, d});
  const auto lstm_out = lstm_->forward(sequence);
  const torch::Tensor last = std::get<0>(std::get<1>(lstm_out)).view({b, h, dims_.lstm_hidden});

  GstOutput out;
  out.present = valid.select(1, t - 1);
  const torch::Tensor raw =
      readout_(last).view({b, h, dims_.horizon, 5}).permute({0, 2, 1, 3});  // [B, K, H, 5]
  out.mu = raw.narrow(-1, 0, 2) * out.present.unsqueeze(1).unsqueeze(-1);
  out.sigma = torch::exp(raw.narrow(-1, 2, 2).clamp(-7.0, 3.0));
  out.rho = torch::tanh(raw.select(-1, 4)) * kMaxRho;
  out.positions = pos.select(1, t - 1).unsqueeze(1) + torch::cumsum(out.mu, 1);
  return out;
}

torch::Tensor GaussianNll(const GstOutput& out, const torch::Tensor& target,
                          const torch::Tensor& mask) {
  const torch::Tensor m = mask * out.present.unsqueeze(1);  // [B, K, H]
  const torch::Tensor z = (target - out.mu) / out.sigma;
  const torch::Tensor nx = z.select(-1, 0), ny = z.select(-1, 1);
  const torch::Tensor one_minus = 1.0 - out.rho * out.rho;
  const torch::Tensor nll = torch::log(out.sigma).sum(-1) + 0.5 * torch::log(one_minus) +
                            (nx * nx - 2.0 * out.rho * nx * ny + ny * ny) / (2.0 * one_minus);
  return (nll * m).sum() / m.sum().clamp_min(1.0);
}

}  // namespace crowdrl::predictor
