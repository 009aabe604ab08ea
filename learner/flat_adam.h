// A network's parameters, their gradients and Adam's moments as views into
// flat buffers, so that the whole-network steps of a PPO minibatch (copy the
// weights to a replica, zero and sum gradients, clip the gradient norm, the
// Adam step, snapshot and restore) are one pass each instead of a handful of
// LibTorch ops per parameter tensor (lite has 39 of them; ~450 ops per
// minibatch before this, docs/performance.md).
//
// torch::optim::Adam stays the serialised form: its per-parameter state
// (step, exp_avg, exp_avg_sq) are views into FlatAdam's moments, so a
// checkpoint written through it reads as before, and one written by an older
// binary resumes. Whatever replaces a parameter's or a moment's storage
// (torch::load's set_, Adam::load) is noticed at the next Attach(), which
// copies the values in and points everything back at the flat buffers.
#ifndef CROWDRL_LEARNER_FLAT_ADAM_H_
#define CROWDRL_LEARNER_FLAT_ADAM_H_

#include <cstdint>
#include <vector>

#include <torch/torch.h>

namespace crowdrl::learner {

// Parameters and gradients of one network in two flat float32 buffers.
class FlatParameters {
 public:
  explicit FlatParameters(std::vector<torch::Tensor> params);

  // Points parameters (and gradients) that no longer live in the buffers back
  // at them, keeping their values. Cheap when nothing moved.
  void Attach();

  torch::Tensor& values() { return values_; }
  torch::Tensor& grads() { return grads_; }
  const std::vector<torch::Tensor>& params() const { return params_; }
  const std::vector<int64_t>& offsets() const { return offsets_; }
  int64_t numel() const { return values_.numel(); }

 private:
  std::vector<torch::Tensor> params_;
  std::vector<int64_t> offsets_;  // params_.size() + 1 entries
  torch::Tensor values_, grads_;
};

// Adam (Kingma & Ba 2015) with LibTorch 1.13's arithmetic: m = b1 m + (1 -
// b1) g, v = b2 v + (1 - b2) g^2, p -= lr / (1 - b1^t) * m / (sqrt(v) /
// sqrt(1 - b2^t) + eps), after clipping g to a global norm as
// torch::nn::utils::clip_grad_norm_ does (g *= min(1, max / (|g| + 1e-6))).
// The norm is summed in double in one pass, so it agrees with LibTorch's
// norm-of-norms to float rounding, not bit for bit.
class FlatAdam {
 public:
  // `adam` must hold exactly the parameters of `params`, in order.
  FlatAdam(FlatParameters* params, torch::optim::Adam* adam);

  // Adopts state that Adam::load put in place; call before each use.
  void Attach();

  // The L2 norm of all gradients (not finite if any gradient is not).
  double GradNorm() const;
  // Clips the gradients to max_norm given their norm, then one Adam step at
  // the optimizer's lr, betas and eps.
  void ClipAndStep(double grad_norm, double max_norm);

  struct Snapshot {
    torch::Tensor values, exp_avg, exp_avg_sq;
    int64_t step = 0;
  };
  Snapshot Take() const;
  void Restore(const Snapshot& s);

  int64_t step() const { return step_; }
  // The optimizer's learning rate (its one parameter group's), which
  // checkpoints store and ClipAndStep uses.
  double lr() const { return options().lr(); }
  void set_lr(double lr);

 private:
  void PublishStep();
  const torch::optim::AdamOptions& options() const;

  FlatParameters* params_;
  torch::optim::Adam* adam_;
  torch::Tensor exp_avg_, exp_avg_sq_;
  int64_t step_ = 0;
};

}  // namespace crowdrl::learner

#endif  // CROWDRL_LEARNER_FLAT_ADAM_H_
