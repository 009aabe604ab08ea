#include "policy/networks.h"

#include <ATen/record_function.h>

#include <cmath>
#include <limits>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "config/enum_spelling.h"
#include "policy/gru_sequence.h"
#include "policy/packed_attention.h"

namespace crowdrl::policy {
namespace {

namespace nn = torch::nn;

nn::Linear OrthoLinear(int in, int out, double gain) {
  nn::Linear linear(in, out);
  torch::NoGradGuard no_grad;
  nn::init::orthogonal_(linear->weight, gain);
  nn::init::zeros_(linear->bias);
  return linear;
}

}  // namespace

absl::StatusOr<NetworkDims> DimsFor(const v1::PolicyConfig& config, int slot_size) {
  NetworkDims d;
  d.kind = config.kind();
  d.slot_size = slot_size;
  d.init_log_std = config.init_log_std();
  switch (config.kind()) {
    case v1::PolicyConfig::LITE:
      return d;  // the struct defaults are the lite sizes
    case v1::PolicyConfig::CROWDNAV:
    case v1::PolicyConfig::DSRNN: {
      const bool attention = config.kind() == v1::PolicyConfig::CROWDNAV;
      d.robot_embed = 256;
      d.human_embed = 128;
      d.attn_size = attention ? 512 : 0;
      d.attn_heads = attention ? 8 : 0;
      d.pre_qkv = attention;
      d.human_feature = 256;
      d.rh_key = 64;
      d.node_embed = 64;
      d.gru_hidden = 128;
      d.output = 256;
      return d;
    }
    default:
      return absl::InvalidArgumentError(absl::StrCat(
          "policy.kind must be one of ", EnumSpellings(v1::PolicyConfig::Kind_descriptor()),
          ", got ", EnumSpelling(config.kind())));
  }
}

int HumanSlots(int obs_size, int slot_size) {
  return (obs_size - kRobotSize - 1) / (slot_size + 1);
}

ObsView SplitObservation(const torch::Tensor& obs, int slot_size) {
  const int64_t b = obs.size(0);
  const int h = HumanSlots(static_cast<int>(obs.size(1)), slot_size);
  ObsView view;
  // CrowdNav++ feeds [temporal_edges (vx, vy), robot_node (7)].
  view.robot = torch::cat({obs.slice(1, kRobotNodeSize, kRobotSize),
                           obs.slice(1, 0, kRobotNodeSize)},
                          1);
  view.humans = obs.slice(1, kRobotSize, kRobotSize + h * slot_size).reshape({b, h, slot_size});
  const int64_t mask_at = kRobotSize + static_cast<int64_t>(h) * slot_size;
  view.mask = obs.slice(1, mask_at, mask_at + h);
  return view;
}

ActorCriticImpl::ActorCriticImpl(const NetworkDims& d) : dims_(d) {
  const double root2 = std::sqrt(2.0);
  robot_linear_ = register_module(
      "robot_linear", nn::Sequential(OrthoLinear(kRobotSize, d.robot_embed, root2),
                                     nn::ReLU()));
  if (d.attn_size > 0) {
    human_embed_ = register_module(
        "human_embed",
        nn::Sequential(nn::Linear(d.slot_size, d.human_embed), nn::ReLU(),
                       nn::Linear(d.human_embed, d.attn_size), nn::ReLU()));
    if (d.pre_qkv) {
      q_ = register_module("q", nn::Linear(d.attn_size, d.attn_size));
      k_ = register_module("k", nn::Linear(d.attn_size, d.attn_size));
      v_ = register_module("v", nn::Linear(d.attn_size, d.attn_size));
    }
    // The parameters of torch.nn.MultiheadAttention(A, heads), with its
    // initialisation (Xavier-uniform input projection, zero biases).
    in_proj_weight_ = register_parameter("in_proj_weight",
                                         torch::empty({3 * d.attn_size, d.attn_size}));
    in_proj_bias_ = register_parameter("in_proj_bias", torch::zeros({3 * d.attn_size}));
    {
      torch::NoGradGuard no_grad;
      nn::init::xavier_uniform_(in_proj_weight_);
    }
    out_proj_ = register_module("out_proj", nn::Linear(d.attn_size, d.attn_size));
    {
      torch::NoGradGuard no_grad;
      nn::init::zeros_(out_proj_->bias);
    }
    spatial_linear_ = register_module(
        "spatial_linear",
        nn::Sequential(OrthoLinear(d.attn_size, d.human_feature, root2), nn::ReLU()));
  } else {
    spatial_linear_ = register_module(
        "spatial_linear",
        nn::Sequential(OrthoLinear(d.slot_size, d.human_embed, root2), nn::ReLU(),
                       OrthoLinear(d.human_embed, d.human_feature, root2), nn::ReLU()));
  }
  rh_query_ = register_module("rh_query", nn::Linear(d.robot_embed, d.rh_key));
  rh_key_ = register_module("rh_key", nn::Linear(d.human_feature, d.rh_key));
  robot_node_ = register_module("robot_node", nn::Linear(d.robot_embed, d.node_embed));
  attn_node_ = register_module("attn_node", nn::Linear(d.human_feature, d.node_embed));
  gru_ = register_module("gru", nn::GRUCell(2 * d.node_embed, d.gru_hidden));
  {
    // CrowdNav++'s RNNBase: orthogonal weights (each [3G, in] matrix as a
    // whole, gain 1) and zero biases, where LibTorch's default is uniform
    // in +-1/sqrt(G).
    torch::NoGradGuard no_grad;
    nn::init::orthogonal_(gru_->weight_ih);
    nn::init::orthogonal_(gru_->weight_hh);
    nn::init::zeros_(gru_->bias_ih);
    nn::init::zeros_(gru_->bias_hh);
  }
  gru_out_ = register_module("gru_out", nn::Linear(d.gru_hidden, d.output));
  actor_ = register_module(
      "actor", nn::Sequential(OrthoLinear(d.output, d.output, root2), nn::Tanh(),
                              OrthoLinear(d.output, d.output, root2), nn::Tanh()));
  critic_ = register_module(
      "critic", nn::Sequential(OrthoLinear(d.output, d.output, root2), nn::Tanh(),
                               OrthoLinear(d.output, d.output, root2), nn::Tanh()));
  mean_head_ = register_module("mean_head", OrthoLinear(d.output, 2, 1.0));
  value_head_ = register_module("value_head", OrthoLinear(d.output, 1, root2));
  log_std_ = register_parameter("log_std", torch::full({2}, d.init_log_std));
}

ActorCriticImpl::PackedHumans ActorCriticImpl::EncodeHumans(const torch::Tensor& humans,
                                                            const torch::Tensor& mask) {
  // Hidden slots contribute exactly nothing (their keys are masked, their
  // robot-human attention weight is 0), so every layer runs on the
  // taking-part slots only, packed sample by sample, and the self-attention
  // attends within each sample's rows (PackedSelfAttention).
  const int64_t b = humans.size(0), h = humans.size(1);
  PackedHumans out;
  out.index = mask.reshape({b * h}).nonzero().squeeze(1);
  out.sample = torch::div(out.index, h, "floor");
  const torch::Tensor slots = humans.reshape({b * h, -1}).index_select(0, out.index);  // [N, S]
  if (dims_.attn_size == 0) {
    out.features = spatial_linear_->forward(slots);
    return out;
  }
  // CrowdNav++: q/k/v linears, then torch.nn.MultiheadAttention (its own
  // input projection, scaled dot products per head, key padding mask, output
  // projection), written out here.
  const torch::Tensor e = human_embed_->forward(slots);  // [N, A]
  // q, k, v side by side, [N, 3A].
  torch::Tensor qkv;
  if (!dims_.pre_qkv) {
    qkv = torch::nn::functional::linear(e, in_proj_weight_, in_proj_bias_);
  } else {
    // crowdnav: two linear maps in a row, W_i (W_pre e + b_pre) + b_i. With
    // more rows than features (training minibatches) they are taken as one
    // map with weight W_i W_pre and bias W_i b_pre + b_i: the same function
    // and gradients, one [N, A] x [A, 3A] product instead of two, for three
    // A x A x A products (autograd carries the chain rule through them).
    // With few rows (inference for one actor's envs) those would cost more
    // than they save.
    const std::vector<torch::Tensor> w = in_proj_weight_.chunk(3, 0);
    const std::vector<torch::Tensor> bias = in_proj_bias_.chunk(3, 0);
    torch::nn::Linear* pres[3] = {&q_, &k_, &v_};
    if (e.size(0) > dims_.attn_size) {
      std::vector<torch::Tensor> weights, biases;
      for (int i = 0; i < 3; ++i) {
        weights.push_back(torch::mm(w[i], (*pres[i])->weight));
        biases.push_back(torch::nn::functional::linear((*pres[i])->bias, w[i], bias[i]));
      }
      qkv = torch::nn::functional::linear(e, torch::cat(weights, 0), torch::cat(biases, 0));
    } else {
      std::vector<torch::Tensor> parts;
      for (int i = 0; i < 3; ++i) {
        parts.push_back(torch::nn::functional::linear((*pres[i])->forward(e), w[i], bias[i]));
      }
      qkv = torch::cat(parts, 1);
    }
  }
  const torch::Tensor z = PackedSelfAttention(qkv, GroupStarts(out.sample, b), dims_.attn_heads);
  out.features = spatial_linear_->forward(out_proj_->forward(z));
  return out;
}

ActorCriticOutput ActorCriticImpl::Forward(const torch::Tensor& obs,
                                           const torch::Tensor& hidden,
                                           const torch::Tensor& starts) {
  // RECORD_USER_SCOPE: named spans for `crowdrl bench learner --profile`
  // (free when no profiler runs).
  const int64_t batch = hidden.size(0);
  const int64_t steps = obs.size(0) / batch;
  ObsView view = SplitObservation(obs, dims_.slot_size);
  const int64_t h = view.mask.size(1);
  torch::Tensor robot;  // [TB, R]
  {
    RECORD_USER_SCOPE("net.robot");
    robot = robot_linear_->forward(view.robot);
  }
  torch::Tensor attended;  // [TB, F]
  if (h == 0) {
    attended = torch::zeros({robot.size(0), dims_.human_feature});  // no slots at all
  } else {
    // No visible human: attend to slot 0 (15s), as CrowdNav++'s dummy human.
    const torch::Tensor none_visible = view.mask.sum(1, /*keepdim=*/true).eq(0);
    torch::Tensor first = torch::zeros_like(view.mask);
    first.select(1, 0).fill_(1.0f);
    const torch::Tensor full_mask = torch::where(none_visible, first, view.mask);
    // Slots hidden in every row of the batch contribute exactly nothing (their
    // keys are masked and their attention weights are 0): drop them. The
    // temperature below still uses all H slots, as CrowdNav++.
    // sum(0), not amax(0): LibTorch 1.13's amax over dim 0 took ~3.6 ms on [240, 20].
    const int64_t used = full_mask.sum(0).nonzero().max().item<int64_t>() + 1;
    const torch::Tensor mask = full_mask.slice(1, 0, used);
    PackedHumans humans;
    {
      RECORD_USER_SCOPE("net.humans");
      humans = EncodeHumans(view.humans.slice(1, 0, used), mask);
    }
    RECORD_USER_SCOPE("net.rh_attention");
    const torch::Tensor keys = rh_key_->forward(humans.features);                  // [N, K]
    const torch::Tensor query = rh_query_->forward(robot).index_select(0, humans.sample);
    // CrowdNav++ scales the dot products by H / sqrt(K).
    const double temperature = static_cast<double>(h) / std::sqrt(dims_.rh_key);
    const torch::Tensor score =
        torch::full({robot.size(0) * used}, -1e9, keys.options())
            .index_copy(0, humans.index, (keys * query).sum(-1) * temperature)
            .view({robot.size(0), used});
    const torch::Tensor weights =
        torch::softmax(score, -1).reshape({-1}).index_select(0, humans.index);  // [N]
    attended = torch::zeros({robot.size(0), dims_.human_feature}, keys.options())
                   .index_add(0, humans.sample, weights.unsqueeze(1) * humans.features);
  }

  torch::Tensor seq;  // [T, B, G]
  {
    RECORD_USER_SCOPE("net.gru");
    const torch::Tensor x = torch::cat({torch::relu(robot_node_->forward(robot)),
                                        torch::relu(attn_node_->forward(attended))},
                                       1);
    seq = RunGru(gru_, x.view({steps, batch, -1}), hidden, starts.view({steps, batch}));
  }
  RECORD_USER_SCOPE("net.heads");
  const torch::Tensor y = gru_out_->forward(seq.view({steps * batch, -1}));
  ActorCriticOutput out;
  out.mean = mean_head_->forward(actor_->forward(y));
  out.value = value_head_->forward(critic_->forward(y)).squeeze(-1);
  out.hidden = seq[steps - 1];
  return out;
}

torch::Tensor RunGru(torch::nn::GRUCell& cell, const torch::Tensor& x,
                     const torch::Tensor& h0, const torch::Tensor& starts) {
  const int64_t steps = x.size(0), batch = x.size(1);
  const int64_t g = cell->options.hidden_size();
  // The input projection of all steps in one product; the recurrence is one
  // autograd node (policy/gru_sequence.h).
  const torch::Tensor gi = torch::nn::functional::linear(x.reshape({steps * batch, -1}),
                                                         cell->weight_ih, cell->bias_ih)
                               .view({steps, batch, 3 * g});
  return GruRecurrence(gi, h0, 1.0f - starts, cell->weight_hh, cell->bias_hh);
}

int64_t ActorCriticImpl::ParameterCount() const {
  int64_t n = 0;
  for (const torch::Tensor& p : parameters()) n += p.numel();
  return n;
}

torch::Tensor GaussianLogProb(const torch::Tensor& mean, const torch::Tensor& log_std,
                              const torch::Tensor& action) {
  const torch::Tensor z = (action - mean) * torch::exp(-log_std);
  const double half_log_2pi = 0.5 * std::log(2.0 * M_PI);
  return (-0.5 * z * z - log_std - half_log_2pi).sum(-1);
}

torch::Tensor GaussianEntropy(const torch::Tensor& log_std, int64_t batch) {
  const double half_log_2pi_e = 0.5 * (1.0 + std::log(2.0 * M_PI));
  return (log_std + half_log_2pi_e).sum().expand({batch});
}

}  // namespace crowdrl::policy
