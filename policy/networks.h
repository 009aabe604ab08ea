// Actor-critic networks for crowd navigation, shared by actors (inference)
// and the learner (training). One module, three sizes/variants:
//
//   obs (env/crowd_env.h layout) ──┬── robot [vx, vy, px, py, r, gx, gy, v_pref, θ] (9)
//                                  ├── human slots [H, S] ─┐
//                                  └── mask [H]            │
//   robot ─ Linear(9, R) ─ ReLU ─ r                        │
//   humans ─ Linear(S, E) ─ ReLU ─ Linear(E, A) ─ ReLU ─ [q/k/v Linear(A, A)]
//          ─ MultiheadAttention(A, heads, key mask) ─ Linear(A, F) ─ ReLU ─ h_i
//          ([...]: crowdnav only; lite goes straight to the attention's own
//          input projection, the same function class with fewer products)
//          (dsrnn: no self-attention; Linear(S, E) ─ ReLU ─ Linear(E, F) ─ ReLU)
//   robot-human attention: score_i = <Linear(R, K) r, Linear(F, K) h_i> · H/√K,
//          masked softmax over visible humans, a = Σ_i w_i h_i           (F)
//   [ReLU(Linear(R, N) r), ReLU(Linear(F, N) a)] ─ GRU(2N, G) ─ Linear(G, O) ─ x
//   actor:  x ─ Linear(O, O) ─ Tanh ─ Linear(O, O) ─ Tanh ─ Linear(O, 2) = mean
//   critic: x ─ Linear(O, O) ─ Tanh ─ Linear(O, O) ─ Tanh ─ Linear(O, 1) = value
//   action ~ Normal(mean, exp(log_std)), log_std a free parameter (2)
//
// Sizes (R, E, A, heads, F, K, N, G, O):
//   crowdnav (CrowdNav++ selfAttn_merge_srnn): 256, 128, 512, 8, 256, 64, 64, 128, 256
//   lite:                                       64,  64,  64, 4,  64, 32, 64, 128,  64
//   dsrnn (no self-attention):                 256, 128,   -, -, 256, 64, 64, 128, 256
// Orthogonal initialisation, gain √2 on the hidden linears and 1 on the heads,
// zero biases (CrowdNav++). No input normalisation (CrowdNav++ has none).
// When no human is visible, slot 0 (all 15s, "far away") is attended, as
// CrowdNav++ does with its dummy human; masked slots never reach the output.
#ifndef CROWDRL_POLICY_NETWORKS_H_
#define CROWDRL_POLICY_NETWORKS_H_

#include <string>

#include <torch/torch.h>

#include "absl/status/statusor.h"
#include "crowdrl/v1/config.pb.h"

namespace crowdrl::policy {

struct NetworkDims {
  v1::PolicyConfig::Kind kind = v1::PolicyConfig::LITE;
  int slot_size = 12;     // S: floats per human slot (env SlotSize)
  int robot_embed = 64;   // R
  int human_embed = 64;   // E
  int attn_size = 64;     // A (0: no human-human self-attention)
  int attn_heads = 4;
  // CrowdNav++ applies q/k/v linears before MultiheadAttention's own input
  // projection (two linear maps in a row); lite drops the redundant first.
  bool pre_qkv = false;
  int human_feature = 64;  // F
  int rh_key = 32;         // K
  int node_embed = 64;     // N
  int gru_hidden = 128;    // G
  int output = 64;         // O
  double init_log_std = 0.0;
};

// Dims of policy.kind for the given observation slot size.
absl::StatusOr<NetworkDims> DimsFor(const v1::PolicyConfig& config, int slot_size);

// The observation's robot part (see env/crowd_env.h): kRobotSize floats, the
// first kRobotNodeSize of them the robot node, the rest its velocity; then the
// human slots and their visibility mask.
inline constexpr int kRobotSize = 9;
inline constexpr int kRobotNodeSize = 7;

// The observation split the network reads (see env/crowd_env.h).
struct ObsView {
  torch::Tensor robot;   // [B, 9]
  torch::Tensor humans;  // [B, H, S]
  torch::Tensor mask;    // [B, H] float, 1 = visible
};
ObsView SplitObservation(const torch::Tensor& obs, int slot_size);
// Number of human slots in an observation of `obs_size` floats.
int HumanSlots(int obs_size, int slot_size);

struct ActorCriticOutput {
  torch::Tensor mean;    // [T*B, 2] action mean (m/s)
  torch::Tensor value;   // [T*B]
  torch::Tensor hidden;  // [B, G] GRU state after the last step
};

class ActorCriticImpl : public torch::nn::Module {
 public:
  explicit ActorCriticImpl(const NetworkDims& dims);

  // obs: [T*B, D] (time-major: row t*B + b); hidden: [B, G] state before
  // step 0; starts: [T*B] float, 1 where a new episode begins at that step
  // (the GRU state is zeroed there), else 0.
  ActorCriticOutput Forward(const torch::Tensor& obs, const torch::Tensor& hidden,
                            const torch::Tensor& starts);

  // One inference step (T = 1), without autograd: Forward's function for
  // obs [B, D], hidden [B, G], starts [B], computed directly (a dozen matrix
  // products and plain loops instead of ~150 LibTorch ops;
  // policy/inference_step.cc). Equal to Forward up to float rounding
  // (tests/policy/policy_test.cc). What Act() runs.
  ActorCriticOutput Step(const torch::Tensor& obs, const torch::Tensor& hidden,
                         const torch::Tensor& starts);

  const NetworkDims& dims() const { return dims_; }
  torch::Tensor log_std() const { return log_std_; }
  int64_t ParameterCount() const;

 private:
  // humans [B, H', S], mask [B, H'] (1 = takes part) -> packed features.
  // The slots that take part (visible, or the dummy slot 0), packed: their
  // flat indices into [B * H] and the features [N, F] of each.
  struct PackedHumans {
    torch::Tensor index;     // [N] long, row-major into [B, H]
    torch::Tensor sample;    // [N] long, index / H
    torch::Tensor features;  // [N, F]
  };
  PackedHumans EncodeHumans(const torch::Tensor& humans, const torch::Tensor& mask);

  NetworkDims dims_;
  torch::nn::Sequential robot_linear_{nullptr};
  torch::nn::Sequential human_embed_{nullptr};
  torch::nn::Linear q_{nullptr}, k_{nullptr}, v_{nullptr};
  torch::Tensor in_proj_weight_, in_proj_bias_;
  torch::nn::Linear out_proj_{nullptr};
  torch::nn::Sequential spatial_linear_{nullptr};
  torch::nn::Linear rh_query_{nullptr}, rh_key_{nullptr};
  torch::nn::Linear robot_node_{nullptr}, attn_node_{nullptr};
  torch::nn::GRUCell gru_{nullptr};
  torch::nn::Linear gru_out_{nullptr};
  torch::nn::Sequential actor_{nullptr}, critic_{nullptr};
  torch::nn::Linear mean_head_{nullptr}, value_head_{nullptr};
  torch::Tensor log_std_;
};
TORCH_MODULE(ActorCritic);

// A GRU cell over a sequence, PyTorch's equations and gate order (r, z, n):
// x [T, B, I], h0 [B, G], starts [T, B] (1 zeroes the state before that
// step). Returns the states after every step, [T, B, G].
torch::Tensor RunGru(torch::nn::GRUCell& cell, const torch::Tensor& x, const torch::Tensor& h0,
                     const torch::Tensor& starts);

// Diagonal Gaussian helpers. log_prob and entropy are summed over the two
// action dimensions.
torch::Tensor GaussianLogProb(const torch::Tensor& mean, const torch::Tensor& log_std,
                              const torch::Tensor& action);
torch::Tensor GaussianEntropy(const torch::Tensor& log_std, int64_t batch);

}  // namespace crowdrl::policy

#endif  // CROWDRL_POLICY_NETWORKS_H_
