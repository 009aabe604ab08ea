#include "learner/flat_adam.h"

#include <sstream>
#include <vector>

#include <gtest/gtest.h>
#include <torch/torch.h>

namespace crowdrl::learner {
namespace {

// A small net with the kinds of parameters the policies have (matrices,
// biases, a free vector).
struct Net : torch::nn::Module {
  Net() {
    a = register_module("a", torch::nn::Linear(5, 7));
    b = register_module("b", torch::nn::Linear(7, 3));
    s = register_parameter("s", torch::zeros({2}));
  }
  torch::Tensor Loss(const torch::Tensor& x) {
    return (b->forward(torch::tanh(a->forward(x))).pow(2).sum() + (s * 3.0).pow(2).sum());
  }
  torch::nn::Linear a{nullptr}, b{nullptr};
  torch::Tensor s;
};

std::vector<torch::Tensor> Copy(const std::vector<torch::Tensor>& ts) {
  std::vector<torch::Tensor> out;
  for (const torch::Tensor& t : ts) out.push_back(t.detach().clone());
  return out;
}

void ExpectClose(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(torch::allclose(a[i], b[i], 1e-5, 1e-7))
        << "tensor " << i << ": max difference " << (a[i] - b[i]).abs().max();
  }
}

// Steps a net with LibTorch's clip_grad_norm_ + Adam and a copy with
// FlatAdam on the same data: weights, moments and norms agree to float
// rounding over steps where the clip binds and where it does not.
TEST(FlatAdamTest, MatchesLibTorchClipAndAdam) {
  torch::manual_seed(3);
  auto reference = std::make_shared<Net>();
  auto flat_net = std::make_shared<Net>();
  {
    torch::NoGradGuard no_grad;
    for (size_t i = 0; i < reference->parameters().size(); ++i) {
      flat_net->parameters()[i].copy_(reference->parameters()[i]);
    }
  }
  const auto options = torch::optim::AdamOptions(3e-3).eps(1e-5);
  torch::optim::Adam ref_adam(reference->parameters(), options);
  FlatParameters params(flat_net->parameters());
  torch::optim::Adam adam(flat_net->parameters(), options);
  FlatAdam flat(&params, &adam);
  int clipped = 0;
  for (int step = 0; step < 12; ++step) {
    const torch::Tensor x = torch::randn({4, 5}) * (step % 3 == 0 ? 10.0 : 0.1);
    const double max_norm = 8.0;  // binds on the large-x steps only (norms ~4 and ~15)
    ref_adam.zero_grad();
    reference->Loss(x).backward();
    const double ref_norm = torch::nn::utils::clip_grad_norm_(reference->parameters(), max_norm);
    ref_adam.step();

    params.grads().zero_();
    flat_net->Loss(x).backward();
    const double norm = flat.GradNorm();
    EXPECT_NEAR(norm, ref_norm, 1e-5 * ref_norm) << "step " << step;
    flat.ClipAndStep(norm, max_norm);
    if (ref_norm > max_norm) ++clipped;
  }
  EXPECT_GT(clipped, 0);
  EXPECT_LT(clipped, 12);
  ExpectClose(Copy(flat_net->parameters()), Copy(reference->parameters()));
  for (const torch::Tensor& p : reference->parameters()) {
    const auto key = c10::guts::to_string(p.unsafeGetTensorImpl());
    ASSERT_EQ(ref_adam.state().count(key), 1u);
  }
  std::vector<torch::Tensor> ref_moments, moments;
  for (size_t i = 0; i < reference->parameters().size(); ++i) {
    auto& r = static_cast<torch::optim::AdamParamState&>(*ref_adam.state().at(
        c10::guts::to_string(reference->parameters()[i].unsafeGetTensorImpl())));
    auto& f = static_cast<torch::optim::AdamParamState&>(*adam.state().at(
        c10::guts::to_string(flat_net->parameters()[i].unsafeGetTensorImpl())));
    EXPECT_EQ(r.step(), f.step());
    ref_moments.push_back(r.exp_avg());
    ref_moments.push_back(r.exp_avg_sq());
    moments.push_back(f.exp_avg());
    moments.push_back(f.exp_avg_sq());
  }
  ExpectClose(moments, ref_moments);
  // Whole-network ops act on the parameters themselves.
  EXPECT_EQ(params.numel(), 5 * 7 + 7 + 7 * 3 + 3 + 2);
  params.values().fill_(0.25f);
  EXPECT_TRUE(torch::equal(flat_net->s, torch::full({2}, 0.25f)));
}

// What a checkpoint load does: torch::load replaces the parameters' storage
// (set_) and Adam::load the moments. Attach takes their values into the flat
// buffers and the next step goes on from them, as an unflattened Adam would.
TEST(FlatAdamTest, AttachAdoptsLoadedWeightsAndMoments) {
  torch::manual_seed(4);
  auto source = std::make_shared<Net>();
  torch::optim::Adam source_adam(source->parameters(), torch::optim::AdamOptions(1e-2));
  for (int step = 0; step < 3; ++step) {
    source_adam.zero_grad();
    source->Loss(torch::randn({4, 5})).backward();
    source_adam.step();
  }
  std::stringstream weights, moments;
  torch::save(source, weights);
  torch::serialize::OutputArchive archive;
  source_adam.save(archive);
  archive.save_to(moments);

  auto net = std::make_shared<Net>();
  FlatParameters params(net->parameters());
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(1e-2));
  FlatAdam flat(&params, &adam);
  torch::load(net, weights);
  torch::serialize::InputArchive in;
  in.load_from(moments);
  adam.load(in);
  flat.Attach();
  EXPECT_EQ(flat.step(), 3);
  ExpectClose(Copy(net->parameters()), Copy(source->parameters()));
  // Both go on with the same data.
  const torch::Tensor x = torch::randn({4, 5});
  source_adam.zero_grad();
  source->Loss(x).backward();
  source_adam.step();
  params.grads().zero_();
  net->Loss(x).backward();
  flat.ClipAndStep(flat.GradNorm(), 1e9);
  ExpectClose(Copy(net->parameters()), Copy(source->parameters()));
  // And the parameters live in the flat buffer again.
  params.values().zero_();
  EXPECT_EQ(net->s.abs().sum().item<float>(), 0.0f);
}

TEST(FlatAdamTest, RestoreUndoesSteps) {
  auto net = std::make_shared<Net>();
  FlatParameters params(net->parameters());
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(1e-2));
  FlatAdam flat(&params, &adam);
  const FlatAdam::Snapshot before = flat.Take();
  net->Loss(torch::ones({2, 5})).backward();
  flat.ClipAndStep(flat.GradNorm(), 1.0);
  EXPECT_FALSE(torch::equal(params.values(), before.values));
  flat.Restore(before);
  EXPECT_TRUE(torch::equal(params.values(), before.values));
  EXPECT_EQ(flat.step(), 0);
  EXPECT_EQ(params.grads().abs().sum().item<float>(), 0.0f);
}

}  // namespace
}  // namespace crowdrl::learner
