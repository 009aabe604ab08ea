#include "predictor/gst_inference.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "env/check.h"
#include "policy/raw_kernels.h"

namespace crowdrl::predictor {
namespace {

constexpr float kLayerNormEps = 1e-5f;  // torch::nn::LayerNorm's default

using Params = torch::OrderedDict<std::string, torch::Tensor>;

const torch::Tensor& Param(const Params& params, const std::string& name) {
  const torch::Tensor* p = params.find(name);
  CROWDRL_CHECK(p != nullptr, "GstInference: a parameter GstNetImpl registers is missing");
  return *p;
}

std::vector<float> ToVector(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kFloat32).contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

// x [n] <- LayerNorm(x) with the biased variance, as torch does.
void LayerNorm(float* x, int n, const float* gamma, const float* beta) {
  float mean = 0.0f;
  for (int k = 0; k < n; ++k) mean += x[k];
  mean /= static_cast<float>(n);
  float var = 0.0f;
  for (int k = 0; k < n; ++k) var += (x[k] - mean) * (x[k] - mean);
  const float inv = 1.0f / std::sqrt(var / static_cast<float>(n) + kLayerNormEps);
  for (int k = 0; k < n; ++k) x[k] = (x[k] - mean) * inv * gamma[k] + beta[k];
}

// out [rows] = w [rows][2] * v [2] (+ bias).
void Project2(const std::vector<float>& w, const float* v, const float* bias, int rows,
              float* out) {
  for (int k = 0; k < rows; ++k) {
    out[k] = w[2 * k] * v[0] + w[2 * k + 1] * v[1] + (bias != nullptr ? bias[k] : 0.0f);
  }
}

// x [n] <- x - mean(x); returns the biased variance.
float Centre(float* x, int n) {
  float mean = 0.0f;
  for (int k = 0; k < n; ++k) mean += x[k];
  mean /= static_cast<float>(n);
  float var = 0.0f;
  for (int k = 0; k < n; ++k) {
    x[k] -= mean;
    var += x[k] * x[k];
  }
  return var / static_cast<float>(n);
}

}  // namespace

GstInference::Dense GstInference::MakeDense(const torch::Tensor& weight, const torch::Tensor& bias) {
  Dense d;
  d.wt = weight.detach().to(torch::kFloat32).t().contiguous().clone();
  d.bias = bias.detach().to(torch::kFloat32).contiguous().clone();
  return d;
}

void GstInference::Apply(const Dense& layer, const float* in, int64_t rows, float* out) {
  policy::AffineRows(layer.wt, layer.bias, in, rows, out);
}

GstInference::GstInference(GstNetImpl& net) : dims_(net.dims()) {
  const Params params = net.named_parameters(/*recurse=*/true);
  const auto p = [&params](const std::string& name) { return Param(params, name); };
  w_target_ = ToVector(p("edge_target.weight"));
  w_neighbor_ = ToVector(p("edge_neighbor.weight"));
  b_neighbor_ = ToVector(p("edge_neighbor.bias"));
  w_rel_ = ToVector(p("edge_rel.weight"));
  edge_gamma_ = ToVector(p("edge_norm.weight"));
  edge_beta_ = ToVector(p("edge_norm.bias"));
  w_logits_ = ToVector(p("edge_logits.weight"));
  b_logits_ = ToVector(p("edge_logits.bias"));
  ghost_logit_ = ToVector(p("ghost_logit"));
  w_embed_ = ToVector(p("node_embed.weight"));
  b_embed_ = ToVector(p("node_embed.bias"));
  attn_gamma_ = ToVector(p("attn_norm.weight"));
  attn_beta_ = ToVector(p("attn_norm.bias"));
  ff_gamma_ = ToVector(p("ff_norm.weight"));
  ff_beta_ = ToVector(p("ff_norm.bias"));
  qkv_ = MakeDense(torch::cat({p("q.weight"), p("k.weight"), p("v.weight")}, 0),
                   torch::cat({p("q.bias"), p("k.bias"), p("v.bias")}, 0));
  out_ = MakeDense(p("out.weight"), p("out.bias"));
  ff1_ = MakeDense(p("ff1.weight"), p("ff1.bias"));
  ff2_ = MakeDense(p("ff2.weight"), p("ff2.bias"));
  lstm_input_ = MakeDense(p("lstm.weight_ih_l0"), p("lstm.bias_ih_l0") + p("lstm.bias_hh_l0"));
  lstm_hidden_wt_ = p("lstm.weight_hh_l0").detach().t().contiguous().clone();
  readout_ = MakeDense(p("readout.weight"), p("readout.bias"));
}

void GstInference::Predict(int batch, int width, const float* positions, const uint8_t* valid,
                           float* out) const {
  const int t_len = dims_.history, horizon = dims_.horizon, d = dims_.embed;
  const int de = dims_.edge_hidden, e_heads = dims_.edge_heads, n_heads = dims_.node_heads;
  const int dh = d / n_heads, l = dims_.lstm_hidden, ff = dims_.feedforward;
  const int64_t w = width;
  std::fill(out, out + static_cast<int64_t>(batch) * horizon * w * 2, 0.0f);
  if (batch <= 0 || w <= 0) return;
  c10::InferenceMode inference;

  // The seen (env, frame, human) cells, numbered in input order: the rows of
  // everything below. row[cell] = -1 where unseen.
  const int64_t cells = static_cast<int64_t>(batch) * t_len * w;
  std::vector<int32_t> row(cells, -1);
  int64_t rows = 0;
  for (int64_t c = 0; c < cells; ++c) {
    if (valid[c]) row[c] = static_cast<int32_t>(rows++);
  }
  if (rows == 0) return;
  // Displacement from the previous frame, 0 when that frame is unseen.
  std::vector<float> disp(2 * rows, 0.0f);
  for (int64_t c = 0; c < cells; ++c) {
    const int32_t n = row[c];
    const bool first_frame = (c / w) % t_len == 0;
    if (n < 0 || first_frame || !valid[c - w]) continue;
    disp[2 * n] = positions[2 * c] - positions[2 * (c - w)];
    disp[2 * n + 1] = positions[2 * c + 1] - positions[2 * (c - w) + 1];
  }

  // Edge selector, per frame: logits_ij = Linear(ReLU(LayerNorm(a_i + c_j)))
  // over the seen pairs, arg max per head against the ghost's logit.
  // LayerNorm(a_i + c_j) from the centred rows (as SeparableLayerNorm).
  // The loops run over the neighbours j innermost (c is stored transposed,
  // [De][j]), so that they vectorise: no float reductions in the pair loops.
  std::vector<int32_t> picks(rows * e_heads);  // row of the pick; -1 = ghost
  {
    std::vector<float> ca(w * de), ct(de * w), var_a(w), var_c(w), rel(de), c(de);
    std::vector<float> cross(w * w), inv(w * w), z(w * w), logits(e_heads * w * w);
    std::vector<int32_t> seen;
    for (int64_t frame = 0; frame < static_cast<int64_t>(batch) * t_len; ++frame) {
      seen.clear();
      for (int64_t i = 0; i < w; ++i) {
        if (row[frame * w + i] >= 0) seen.push_back(static_cast<int32_t>(i));
      }
      const int64_t js = static_cast<int64_t>(seen.size());
      for (int64_t s = 0; s < js; ++s) {
        const int32_t n = row[frame * w + seen[s]];
        const float* pos = positions + 2 * (frame * w + seen[s]);
        float* a = &ca[s * de];
        Project2(w_rel_, pos, nullptr, de, rel.data());
        Project2(w_target_, &disp[2 * n], nullptr, de, a);
        Project2(w_neighbor_, &disp[2 * n], b_neighbor_.data(), de, c.data());
        for (int k = 0; k < de; ++k) {
          a[k] += rel[k];
          c[k] -= rel[k];
        }
        var_a[s] = Centre(a, de);
        var_c[s] = Centre(c.data(), de);
        for (int k = 0; k < de; ++k) ct[k * js + s] = c[k];
      }
      // All js x js pairs of the frame at once, pair p = i * js + j.
      const int64_t pairs = js * js;
      std::fill(cross.begin(), cross.begin() + pairs, 0.0f);
      for (int64_t si = 0; si < js; ++si) {
        const float* a = &ca[si * de];
        float* cr = &cross[si * js];
        for (int k = 0; k < de; ++k) {
          const float* ck = &ct[k * js];
          for (int64_t j = 0; j < js; ++j) cr[j] += a[k] * ck[j];
        }
        for (int64_t j = 0; j < js; ++j) {
          inv[si * js + j] =
              1.0f / std::sqrt(var_a[si] + var_c[j] + (2.0f / de) * cr[j] + kLayerNormEps);
        }
      }
      for (int e = 0; e < e_heads; ++e) {
        std::fill(&logits[e * pairs], &logits[e * pairs] + pairs, b_logits_[e]);
      }
      for (int k = 0; k < de; ++k) {
        const float* ck = &ct[k * js];
        const float gk = edge_gamma_[k], bk = edge_beta_[k];
        for (int64_t si = 0; si < js; ++si) {
          const float ak = ca[si * de + k];
          const float* iv = &inv[si * js];
          float* zi = &z[si * js];
          for (int64_t j = 0; j < js; ++j) zi[j] = std::max(0.0f, (ak + ck[j]) * iv[j] * gk + bk);
        }
        for (int e = 0; e < e_heads; ++e) {
          const float wk = w_logits_[e * de + k];
          float* l = &logits[e * pairs];
          for (int64_t q = 0; q < pairs; ++q) l[q] += wk * z[q];
        }
      }
      for (int64_t si = 0; si < js; ++si) {
        int32_t* pick = &picks[row[frame * w + seen[si]] * e_heads];
        for (int e = 0; e < e_heads; ++e) {
          const float* l = &logits[e * pairs + si * js];
          int64_t best = 0;  // the first maximum, as torch's arg max
          for (int64_t j = 1; j < js; ++j) {
            if (l[j] > l[best]) best = j;
          }
          pick[e] = ghost_logit_[e] > l[best] ? -1 : row[frame * w + seen[best]];
        }
      }
    }
  }

  // Node encoder over the seen rows.
  std::vector<float> x(rows * d), xn(rows * d), qkv(rows * 3 * d), att(rows * d),
      proj(rows * d), hidden(rows * ff);
  for (int64_t n = 0; n < rows; ++n) {
    Project2(w_embed_, &disp[2 * n], b_embed_.data(), d, &x[n * d]);
    std::copy(&x[n * d], &x[n * d] + d, &xn[n * d]);
    LayerNorm(&xn[n * d], d, attn_gamma_.data(), attn_beta_.data());
  }
  Apply(qkv_, xn.data(), rows, qkv.data());
  // The ghost's key and value: those of a zero input, the biases.
  const float* ghost_k = qkv_.bias.data_ptr<float>() + d;
  const float* ghost_v = qkv_.bias.data_ptr<float>() + 2 * d;
  const float scale = 1.0f / std::sqrt(static_cast<float>(dh));
  std::vector<float> scores(e_heads);
  for (int64_t n = 0; n < rows; ++n) {
    const float* q = &qkv[n * 3 * d];
    const int32_t* pick = &picks[n * e_heads];
    for (int hh = 0; hh < n_heads; ++hh) {
      const int off = hh * dh;
      float top = -std::numeric_limits<float>::infinity();
      for (int e = 0; e < e_heads; ++e) {
        const float* k = pick[e] < 0 ? ghost_k : &qkv[pick[e] * 3 * d + d];
        scores[e] = policy::Dot(q + off, k + off, dh) * scale;
        top = std::max(top, scores[e]);
      }
      float sum = 0.0f;
      for (int e = 0; e < e_heads; ++e) {
        scores[e] = std::exp(scores[e] - top);
        sum += scores[e];
      }
      float* a = &att[n * d + off];
      std::fill(a, a + dh, 0.0f);
      for (int e = 0; e < e_heads; ++e) {
        const float* v = pick[e] < 0 ? ghost_v : &qkv[pick[e] * 3 * d + 2 * d];
        const float weight = scores[e] / sum;
        for (int u = 0; u < dh; ++u) a[u] += weight * v[off + u];
      }
    }
  }
  Apply(out_, att.data(), rows, proj.data());
  for (int64_t k = 0; k < rows * d; ++k) x[k] += proj[k];
  std::copy(x.begin(), x.end(), xn.begin());
  for (int64_t n = 0; n < rows; ++n) {
    LayerNorm(&xn[n * d], d, ff_gamma_.data(), ff_beta_.data());
  }
  Apply(ff1_, xn.data(), rows, hidden.data());
  for (float& v : hidden) v = std::max(v, 0.0f);
  Apply(ff2_, hidden.data(), rows, proj.data());
  for (int64_t k = 0; k < rows * d; ++k) x[k] += proj[k];

  // Temporal: the LSTM over the T frames of each human seen at the newest
  // frame (input 0 at unseen frames: the bias alone).
  std::vector<int64_t> present;  // b * w + i
  for (int64_t b = 0; b < batch; ++b) {
    for (int64_t i = 0; i < w; ++i) {
      if (valid[(b * t_len + t_len - 1) * w + i]) present.push_back(b * w + i);
    }
  }
  const int64_t np = static_cast<int64_t>(present.size());
  if (np == 0) return;  // nothing seen at the newest frame: all zeros
  std::vector<float> xin(rows * 4 * l);
  Apply(lstm_input_, x.data(), rows, xin.data());
  const float* bias_only = lstm_input_.bias.data_ptr<float>();
  std::vector<float> h(np * l, 0.0f), cell(np * l, 0.0f), gates(np * 4 * l, 0.0f);
  for (int t = 0; t < t_len; ++t) {
    if (t > 0) {
      const torch::Tensor hs = torch::from_blob(h.data(), {np, l}, torch::kFloat32);
      torch::Tensor gs = torch::from_blob(gates.data(), {np, 4 * l}, torch::kFloat32);
      torch::mm_out(gs, hs, lstm_hidden_wt_);
    }
    for (int64_t p = 0; p < np; ++p) {
      const int64_t b = present[p] / w, i = present[p] % w;
      const int32_t n = row[(b * t_len + t) * w + i];
      const float* in = n >= 0 ? &xin[n * 4 * l] : bias_only;
      Eigen::Map<Eigen::ArrayXf> g(&gates[p * 4 * l], 4 * l);
      g += Eigen::Map<const Eigen::ArrayXf>(in, 4 * l);
      // torch's gate order: input, forget, cell, output.
      g.segment(0, 2 * l) = g.segment(0, 2 * l).logistic();
      g.segment(2 * l, l) = g.segment(2 * l, l).tanh();
      g.segment(3 * l, l) = g.segment(3 * l, l).logistic();
      Eigen::Map<Eigen::ArrayXf> c(&cell[p * l], l), hp(&h[p * l], l);
      c = g.segment(l, l) * c + g.segment(0, l) * g.segment(2 * l, l);
      hp = g.segment(3 * l, l) * c.tanh();
    }
  }

  // Readout: the means of the K displacements, summed onto the newest position.
  std::vector<float> raw(np * 5 * horizon);
  Apply(readout_, h.data(), np, raw.data());
  for (int64_t p = 0; p < np; ++p) {
    const int64_t b = present[p] / w, i = present[p] % w;
    const float* last = positions + 2 * ((b * t_len + t_len - 1) * w + i);
    float sx = 0.0f, sy = 0.0f;
    for (int k = 0; k < horizon; ++k) {
      sx += raw[p * 5 * horizon + 5 * k];
      sy += raw[p * 5 * horizon + 5 * k + 1];
      float* o = out + 2 * ((b * horizon + k) * w + i);
      o[0] = last[0] + sx;
      o[1] = last[1] + sy;
    }
  }
}

}  // namespace crowdrl::predictor
