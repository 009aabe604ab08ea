// ActorCriticImpl::Step: one inference step computed directly. Forward, run
// for one step of a few envs, dispatches ~150 small LibTorch ops (slicing,
// masks, packing, the attention's layout changes, GRU gates); here the same
// function is a dozen matrix products (LibTorch's addmm, so its BLAS) on
// per-thread buffers, and plain loops for the rest. It reads the
// module's parameters at every call, so it always acts with the weights the
// module holds.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "policy/networks.h"
#include "policy/packed_attention.h"
#include "policy/raw_kernels.h"

namespace crowdrl::policy {
namespace {

namespace nn = torch::nn;

// y [rows, out] = x [rows, in] W^T + b.
void Dense(const torch::Tensor& weight, const torch::Tensor& bias, const float* x, int64_t rows,
           float* y) {
  AffineRows(weight.t(), bias, x, rows, y);
}

void Dense(const nn::LinearImpl& layer, const float* x, int64_t rows, float* y) {
  Dense(layer.weight, layer.bias, x, rows, y);
}

// Layer i of a Sequential built by the constructor (a Linear there).
const nn::LinearImpl& LinearAt(const nn::Sequential& seq, size_t i) {
  return *seq->ptr(i)->as<nn::LinearImpl>();
}

// The call's buffers, one per use and kept per thread, so that their
// capacity (and pages) carry over from call to call: fresh vectors of these
// sizes cost a page fault per page on every call. Contents are not kept.
enum Buffer {
  kRobotIn,
  kRobot,
  kSlots,
  kFeatures,
  kEmbed1,
  kEmbed,
  kQkv,
  kPre,
  kPart,
  kZ,
  kScores,
  kProjected,
  kAttended,
  kKeys,
  kQuery,
  kNode,
  kX,
  kH0,
  kGi,
  kGh,
  kY,
  kT1,
  kT2,
  kBuffers
};
float* Buf(Buffer which, int64_t size) {
  thread_local std::array<std::vector<float>, kBuffers> buffers;
  std::vector<float>& v = buffers[which];
  if (static_cast<int64_t>(v.size()) < size) v.resize(size);
  return v.data();
}
float* Zeroed(Buffer which, int64_t size) {
  float* p = Buf(which, size);
  std::fill_n(p, size, 0.0f);
  return p;
}

void Relu(float* v, int64_t n) {
  for (int64_t i = 0; i < n; ++i) v[i] = std::max(v[i], 0.0f);
}
void Tanh(float* v, int64_t n) {
  for (int64_t i = 0; i < n; ++i) v[i] = FastTanh(v[i]);
}

}  // namespace

ActorCriticOutput ActorCriticImpl::Step(const torch::Tensor& obs_in, const torch::Tensor& hidden_in,
                                        const torch::Tensor& starts_in) {
  torch::NoGradGuard no_grad;
  const NetworkDims& d = dims_;
  const torch::Tensor obs = obs_in.to(torch::kFloat32).contiguous();
  const torch::Tensor hidden = hidden_in.to(torch::kFloat32).contiguous();
  const torch::Tensor starts = starts_in.to(torch::kFloat32).contiguous();
  const int64_t batch = obs.size(0), width = obs.size(1);
  const int64_t h = HumanSlots(static_cast<int>(width), d.slot_size);
  const int64_t s = d.slot_size;
  const float* o = obs.data_ptr<float>();

  // The robot node, CrowdNav++'s order: [temporal edges (vx, vy), robot node (7)].
  float* robot_in = Buf(kRobotIn, batch * kRobotSize);
  for (int64_t b = 0; b < batch; ++b) {
    const float* row = o + b * width;
    float* r = robot_in + b * kRobotSize;
    std::copy(row + kRobotNodeSize, row + kRobotSize, r);
    std::copy(row, row + kRobotNodeSize, r + (kRobotSize - kRobotNodeSize));
  }
  float* robot = Buf(kRobot, batch * d.robot_embed);
  Dense(LinearAt(robot_linear_, 0), robot_in, batch, robot);
  Relu(robot, batch * d.robot_embed);

  // The slots that take part, sample by sample: the visible ones, or slot 0
  // when none is (CrowdNav++'s dummy human). first[b]..first[b + 1] are
  // sample b's rows of the packed [N, ...] buffers.
  std::vector<int64_t> first(batch + 1, 0);
  auto mask_of = [&](int64_t b) { return o + b * width + kRobotSize + h * s; };
  if (h > 0) {
    for (int64_t b = 0; b < batch; ++b) {
      const int64_t seen =
          std::count_if(mask_of(b), mask_of(b) + h, [](float m) { return m != 0; });
      first[b + 1] = first[b] + std::max<int64_t>(seen, 1);
    }
  }
  const int64_t n = first[batch];
  float* slots = Buf(kSlots, n * s);  // [N, S]
  for (int64_t b = 0; b < batch && h > 0; ++b) {
    const float* humans = o + b * width + kRobotSize;
    float* to = slots + first[b] * s;
    for (int64_t j = 0; j < h; ++j) {
      if (mask_of(b)[j] != 0) to = std::copy(humans + j * s, humans + (j + 1) * s, to);
    }
    if (to == slots + first[b] * s) std::copy(humans, humans + s, to);  // the dummy slot 0
  }

  const int64_t f = d.human_feature;
  float* features = Buf(kFeatures, n * f);  // [N, F]
  if (n > 0 && d.attn_size == 0) {
    float* e = Buf(kEmbed, n * d.human_embed);
    Dense(LinearAt(spatial_linear_, 0), slots, n, e);
    Relu(e, n * d.human_embed);
    Dense(LinearAt(spatial_linear_, 2), e, n, features);
    Relu(features, n * f);
  } else if (n > 0) {
    const int64_t a = d.attn_size, heads = d.attn_heads, hd = a / heads;
    float* e1 = Buf(kEmbed1, n * d.human_embed);
    float* e = Buf(kEmbed, n * a);
    Dense(LinearAt(human_embed_, 0), slots, n, e1);
    Relu(e1, n * d.human_embed);
    Dense(LinearAt(human_embed_, 2), e1, n, e);
    Relu(e, n * a);
    // q, k, v: [N, 3A], MultiheadAttention's input projection (after
    // CrowdNav++'s own q/k/v linears when pre_qkv).
    float* qkv = Buf(kQkv, n * 3 * a);
    if (d.pre_qkv) {
      float* pre = Buf(kPre, n * a);
      float* part = Buf(kPart, n * a);
      const nn::LinearImpl* pres[3] = {q_.get(), k_.get(), v_.get()};
      for (int i = 0; i < 3; ++i) {
        Dense(*pres[i], e, n, pre);
        Dense(in_proj_weight_.slice(0, i * a, (i + 1) * a),
              in_proj_bias_.slice(0, i * a, (i + 1) * a), pre, n, part);
        for (int64_t r = 0; r < n; ++r) {
          std::copy(part + r * a, part + (r + 1) * a, qkv + r * 3 * a + i * a);
        }
      }
    } else {
      Dense(in_proj_weight_, in_proj_bias_, e, n, qkv);
    }
    // Scaled dot-product attention per sample and head over its own slots.
    float* z = Buf(kZ, n * a);
    AttendWithinGroups(qkv, qkv + a, qkv + 2 * a, 3 * a, first.data(), batch, heads, hd, z, a,
                       /*weights=*/nullptr);
    float* projected = Buf(kProjected, n * a);
    Dense(*out_proj_, z, n, projected);
    Dense(LinearAt(spatial_linear_, 0), projected, n, features);
    Relu(features, n * f);
  }

  // Robot-human attention: softmax over each sample's slots of key . query,
  // scaled by H / sqrt(K) as CrowdNav++ (H: all slots, taking part or not).
  float* attended = Zeroed(kAttended, batch * f);
  if (n > 0) {
    const int64_t kk = d.rh_key;
    float* keys = Buf(kKeys, n * kk);
    float* query = Buf(kQuery, batch * kk);
    float* w = Buf(kScores, h);
    Dense(*rh_key_, features, n, keys);
    Dense(*rh_query_, robot, batch, query);
    const float temperature = static_cast<float>(h) / std::sqrt(static_cast<float>(kk));
    for (int64_t b = 0; b < batch; ++b) {
      const int64_t r0 = first[b], m = first[b + 1] - r0;
      for (int64_t j = 0; j < m; ++j) {
        w[j] = Dot(keys + (r0 + j) * kk, query + b * kk, kk) * temperature;
      }
      SoftmaxInPlace(w, m);
      float* out = attended + b * f;
      for (int64_t j = 0; j < m; ++j) {
        for (int64_t c = 0; c < f; ++c) out[c] += w[j] * features[(r0 + j) * f + c];
      }
    }
  }

  // GRU input [robot node, attention node], then one GRU step from the state
  // (zeroed where an episode starts), PyTorch's gates (r, z, n).
  const int64_t ne = d.node_embed, g = d.gru_hidden;
  float* node = Buf(kNode, batch * ne);
  float* x = Buf(kX, batch * 2 * ne);
  const float* sources[2] = {robot, attended};
  const nn::LinearImpl* nodes[2] = {robot_node_.get(), attn_node_.get()};
  for (int i = 0; i < 2; ++i) {
    Dense(*nodes[i], sources[i], batch, node);
    for (int64_t b = 0; b < batch; ++b) {
      for (int64_t c = 0; c < ne; ++c)
        x[b * 2 * ne + i * ne + c] = std::max(node[b * ne + c], 0.0f);
    }
  }
  float* h0 = Buf(kH0, batch * g);
  float* gi = Buf(kGi, batch * 3 * g);
  float* gh = Buf(kGh, batch * 3 * g);
  const float* hid = hidden.data_ptr<float>();
  const float* st = starts.data_ptr<float>();
  for (int64_t b = 0; b < batch; ++b) {
    for (int64_t c = 0; c < g; ++c) h0[b * g + c] = hid[b * g + c] * (1.0f - st[b]);
  }
  Dense(gru_->weight_ih, gru_->bias_ih, x, batch, gi);
  Dense(gru_->weight_hh, gru_->bias_hh, h0, batch, gh);
  torch::Tensor next = torch::empty({batch, g}, torch::kFloat32);
  float* hn = next.data_ptr<float>();
  for (int64_t b = 0; b < batch; ++b) {
    const float* gib = gi + b * 3 * g;
    const float* ghb = gh + b * 3 * g;
    for (int64_t c = 0; c < g; ++c) {
      const float r = Sigmoid(gib[c] + ghb[c]);
      const float zg = Sigmoid(gib[g + c] + ghb[g + c]);
      const float nv = FastTanh(gib[2 * g + c] + r * ghb[2 * g + c]);
      hn[b * g + c] = nv + zg * (h0[b * g + c] - nv);
    }
  }

  // Heads.
  const int64_t out_size = d.output;
  float* y = Buf(kY, batch * out_size);
  float* t1 = Buf(kT1, batch * out_size);
  float* t2 = Buf(kT2, batch * out_size);
  Dense(*gru_out_, hn, batch, y);
  ActorCriticOutput out;
  out.mean = torch::empty({batch, 2}, torch::kFloat32);
  out.value = torch::empty({batch, 1}, torch::kFloat32);
  const nn::Sequential* towers[2] = {&actor_, &critic_};
  const nn::LinearImpl* heads[2] = {mean_head_.get(), value_head_.get()};
  float* results[2] = {out.mean.data_ptr<float>(), out.value.data_ptr<float>()};
  for (int i = 0; i < 2; ++i) {
    Dense(LinearAt(*towers[i], 0), y, batch, t1);
    Tanh(t1, batch * out_size);
    Dense(LinearAt(*towers[i], 2), t1, batch, t2);
    Tanh(t2, batch * out_size);
    Dense(*heads[i], t2, batch, results[i]);
  }
  out.value = out.value.squeeze(-1);
  out.hidden = next;
  return out;
}

}  // namespace crowdrl::policy
