// The fused GRU recurrence against the op-by-op formulation LibTorch's
// autograd differentiates: the same outputs, and the same gradients for
// every input, with episode resets inside the sequence.
#include "policy/gru_sequence.h"

#include <vector>

#include "gtest/gtest.h"

namespace crowdrl::policy {
namespace {

// PyTorch's GRU cell equations, one LibTorch op at a time.
torch::Tensor Reference(const torch::Tensor& gi, const torch::Tensor& h0,
                        const torch::Tensor& keep, const torch::Tensor& w_hh,
                        const torch::Tensor& b_hh) {
  std::vector<torch::Tensor> outputs;
  torch::Tensor hx = h0;
  for (int64_t t = 0; t < gi.size(0); ++t) {
    const torch::Tensor h = hx * keep[t].unsqueeze(-1);
    const torch::Tensor gh = torch::nn::functional::linear(h, w_hh, b_hh);
    const std::vector<torch::Tensor> i = gi[t].chunk(3, 1);
    const std::vector<torch::Tensor> hh = gh.chunk(3, 1);
    const torch::Tensor r = torch::sigmoid(i[0] + hh[0]);
    const torch::Tensor z = torch::sigmoid(i[1] + hh[1]);
    const torch::Tensor n = torch::tanh(i[2] + r * hh[2]);
    hx = (1 - z) * n + z * h;
    outputs.push_back(hx);
  }
  return torch::stack(outputs);
}

struct Inputs {
  torch::Tensor gi, h0, keep, w_hh, b_hh;
};

Inputs MakeInputs(int64_t steps, int64_t batch, int64_t g, uint64_t seed) {
  torch::manual_seed(seed);
  Inputs in;
  in.gi = torch::randn({steps, batch, 3 * g}).requires_grad_();
  in.h0 = torch::randn({batch, g}).requires_grad_();
  in.keep = torch::ones({steps, batch});
  in.keep[2][1] = 0.0f;  // env 1 starts a new episode at step 2
  in.keep[0][0] = 0.0f;  // env 0 at step 0 (h0 unused there)
  in.w_hh = (0.5 * torch::randn({3 * g, g})).requires_grad_();
  in.b_hh = torch::randn({3 * g}).requires_grad_();
  return in;
}

TEST(GruRecurrenceTest, OutputsMatchTheOpByOpCell) {
  const Inputs in = MakeInputs(6, 3, 5, 1);
  const torch::Tensor ours =
      GruRecurrence(in.gi, in.h0, in.keep, in.w_hh, in.b_hh);
  const torch::Tensor ref = Reference(in.gi, in.h0, in.keep, in.w_hh, in.b_hh);
  ASSERT_EQ(ours.sizes(), ref.sizes());
  EXPECT_TRUE(torch::allclose(ours, ref, 1e-5, 1e-6))
      << (ours - ref).abs().max();
}

TEST(GruRecurrenceTest, GradientsMatchAutograd) {
  const Inputs a = MakeInputs(7, 4, 6, 2);
  const Inputs b = MakeInputs(7, 4, 6, 2);  // the same values, separate graphs
  // A loss that weighs every step's output differently.
  const torch::Tensor weight = torch::randn({7, 4, 6});
  (GruRecurrence(a.gi, a.h0, a.keep, a.w_hh, a.b_hh) * weight).sum().backward();
  (Reference(b.gi, b.h0, b.keep, b.w_hh, b.b_hh) * weight).sum().backward();
  const std::vector<
      std::pair<const char*, std::pair<torch::Tensor, torch::Tensor>>>
      grads = {{"gi", {a.gi.grad(), b.gi.grad()}},
               {"h0", {a.h0.grad(), b.h0.grad()}},
               {"w_hh", {a.w_hh.grad(), b.w_hh.grad()}},
               {"b_hh", {a.b_hh.grad(), b.b_hh.grad()}}};
  for (const auto& [name, pair] : grads) {
    ASSERT_TRUE(pair.first.defined()) << name;
    EXPECT_TRUE(torch::allclose(pair.first, pair.second, 1e-4, 1e-5))
        << name << ": max difference "
        << (pair.first - pair.second).abs().max();
  }
  // The reset at step 0 of env 0 cuts h0's row 0 off entirely.
  EXPECT_EQ(a.h0.grad()[0].abs().sum().item<float>(), 0.0f);
}

TEST(GruRecurrenceTest, RunsWithoutGradients) {
  const Inputs in = MakeInputs(3, 2, 4, 3);
  torch::NoGradGuard no_grad;
  const torch::Tensor out =
      GruRecurrence(in.gi, in.h0, in.keep, in.w_hh, in.b_hh);
  EXPECT_FALSE(out.requires_grad());
  EXPECT_TRUE(torch::allclose(
      out, Reference(in.gi, in.h0, in.keep, in.w_hh, in.b_hh), 1e-5, 1e-6));
}

}  // namespace
}  // namespace crowdrl::policy
