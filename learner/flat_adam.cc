#include "learner/flat_adam.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <utility>

#include "env/check.h"

namespace crowdrl::learner {
namespace {

// A slice of `flat` shaped like `like`.
torch::Tensor ViewOf(const torch::Tensor& flat, int64_t offset, const torch::Tensor& like) {
  return flat.slice(0, offset, offset + like.numel()).view(like.sizes());
}

bool LivesAt(const torch::Tensor& t, const torch::Tensor& flat, int64_t offset) {
  return t.defined() && t.is_contiguous() && t.scalar_type() == torch::kFloat32 &&
         t.data_ptr<float>() == flat.data_ptr<float>() + offset;
}

std::string StateKey(const torch::Tensor& p) {
  return c10::guts::to_string(p.unsafeGetTensorImpl());
}

}  // namespace

FlatParameters::FlatParameters(std::vector<torch::Tensor> params) : params_(std::move(params)) {
  offsets_.push_back(0);
  for (const torch::Tensor& p : params_) {
    CROWDRL_CHECK(p.scalar_type() == torch::kFloat32, "FlatParameters: float32 parameters only");
    offsets_.push_back(offsets_.back() + p.numel());
  }
  values_ = torch::empty({offsets_.back()}, torch::kFloat32);
  grads_ = torch::zeros({offsets_.back()}, torch::kFloat32);
  Attach();
}

void FlatParameters::Attach() {
  torch::NoGradGuard no_grad;
  for (size_t i = 0; i < params_.size(); ++i) {
    torch::Tensor& p = params_[i];
    const int64_t at = offsets_[i];
    if (!LivesAt(p, values_, at)) {
      torch::Tensor view = ViewOf(values_, at, p);
      view.copy_(p.detach());
      p.set_data(view);
    }
    if (!LivesAt(p.grad(), grads_, at)) {
      torch::Tensor view = ViewOf(grads_, at, p);
      if (p.grad().defined()) {
        view.copy_(p.grad());
      } else {
        view.zero_();
      }
      p.mutable_grad() = view;
    }
  }
}

FlatAdam::FlatAdam(FlatParameters* params, torch::optim::Adam* adam)
    : params_(params), adam_(adam) {
  CROWDRL_CHECK(adam_->param_groups().size() == 1 &&
                    adam_->param_groups()[0].params().size() == params_->params().size(),
                "FlatAdam: the optimizer must hold exactly the flat parameters");
  CROWDRL_CHECK(options().weight_decay() == 0.0 && !options().amsgrad(),
                "FlatAdam: no weight decay, no AMSGrad");
  exp_avg_ = torch::zeros({params_->numel()}, torch::kFloat32);
  exp_avg_sq_ = torch::zeros({params_->numel()}, torch::kFloat32);
  Attach();
}

void FlatAdam::Attach() {
  params_->Attach();
  torch::NoGradGuard no_grad;
  auto& state = adam_->state();
  const std::vector<torch::Tensor>& params = params_->params();
  bool adopted = false;
  int64_t newest = 0;
  for (size_t i = 0; i < params.size(); ++i) {
    const int64_t at = params_->offsets()[i];
    const std::string key = StateKey(params[i]);
    auto it = state.find(key);
    if (it == state.end()) {
      // No moments for this parameter yet: zeros, as Adam starts.
      ViewOf(exp_avg_, at, params[i]).zero_();
      ViewOf(exp_avg_sq_, at, params[i]).zero_();
      auto fresh = std::make_unique<torch::optim::AdamParamState>();
      fresh->step(step_);
      fresh->exp_avg(ViewOf(exp_avg_, at, params[i]));
      fresh->exp_avg_sq(ViewOf(exp_avg_sq_, at, params[i]));
      state[key] = std::move(fresh);
      continue;
    }
    auto& s = static_cast<torch::optim::AdamParamState&>(*it->second);
    if (LivesAt(s.exp_avg(), exp_avg_, at) && LivesAt(s.exp_avg_sq(), exp_avg_sq_, at)) continue;
    // State read from a checkpoint: take its values and its step.
    torch::Tensor m = ViewOf(exp_avg_, at, params[i]);
    torch::Tensor v = ViewOf(exp_avg_sq_, at, params[i]);
    m.copy_(s.exp_avg());
    v.copy_(s.exp_avg_sq());
    s.exp_avg(m);
    s.exp_avg_sq(v);
    adopted = true;
    newest = std::max(newest, s.step());
  }
  // LibTorch counts steps per parameter; crowdrl's updates step every
  // parameter together, so the counts agree (an older checkpoint whose counts
  // differ continues from the largest).
  if (adopted) {
    step_ = newest;
    PublishStep();
  }
}

double FlatAdam::GradNorm() const {
  const float* g = params_->grads().data_ptr<float>();
  double sum = 0.0;
  for (int64_t i = 0, n = params_->numel(); i < n; ++i) {
    sum += static_cast<double>(g[i]) * g[i];
  }
  return std::sqrt(sum);
}

const torch::optim::AdamOptions& FlatAdam::options() const {
  return static_cast<const torch::optim::AdamOptions&>(adam_->param_groups()[0].options());
}

void FlatAdam::set_lr(double lr) {
  static_cast<torch::optim::AdamOptions&>(adam_->param_groups()[0].options()).lr(lr);
}

void FlatAdam::ClipAndStep(double grad_norm, double max_norm) {
  const torch::optim::AdamOptions& options = this->options();
  const double beta1 = std::get<0>(options.betas()), beta2 = std::get<1>(options.betas());
  ++step_;
  const double bias1 = 1.0 - std::pow(beta1, static_cast<double>(step_));
  const double bias2 = 1.0 - std::pow(beta2, static_cast<double>(step_));
  const float clip = static_cast<float>(std::min(1.0, max_norm / (grad_norm + 1e-6)));
  const float b1 = static_cast<float>(beta1), b2 = static_cast<float>(beta2);
  const float a1 = static_cast<float>(1.0 - beta1), a2 = static_cast<float>(1.0 - beta2);
  const float root_bias2 = static_cast<float>(std::sqrt(bias2));
  const float eps = static_cast<float>(options.eps());
  const float step_size = static_cast<float>(-options.lr() / bias1);
  float* p = params_->values().data_ptr<float>();
  float* g = params_->grads().data_ptr<float>();
  float* m = exp_avg_.data_ptr<float>();
  float* v = exp_avg_sq_.data_ptr<float>();
  for (int64_t i = 0, n = params_->numel(); i < n; ++i) {
    const float gi = g[i] * clip;
    g[i] = gi;
    m[i] = m[i] * b1 + a1 * gi;
    v[i] = v[i] * b2 + a2 * gi * gi;
    p[i] = p[i] + step_size * m[i] / (std::sqrt(v[i]) / root_bias2 + eps);
  }
  PublishStep();
}

FlatAdam::Snapshot FlatAdam::Take() const {
  Snapshot s;
  s.values = params_->values().clone();
  s.exp_avg = exp_avg_.clone();
  s.exp_avg_sq = exp_avg_sq_.clone();
  s.step = step_;
  return s;
}

void FlatAdam::Restore(const Snapshot& s) {
  params_->values().copy_(s.values);
  params_->grads().zero_();
  exp_avg_.copy_(s.exp_avg);
  exp_avg_sq_.copy_(s.exp_avg_sq);
  step_ = s.step;
  PublishStep();
}

void FlatAdam::PublishStep() {
  auto& state = adam_->state();
  for (const torch::Tensor& p : params_->params()) {
    auto it = state.find(StateKey(p));
    if (it != state.end()) static_cast<torch::optim::AdamParamState&>(*it->second).step(step_);
  }
}

}  // namespace crowdrl::learner
