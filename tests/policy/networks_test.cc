// Tests for policy/networks.h: sizes, masking, recurrent resets, any number
// of human slots.
#include "policy/networks.h"

#include <set>

#include "absl/strings/str_cat.h"
#include "config/config.h"
#include "config/env_params.h"
#include "env/crowd_env.h"
#include "gtest/gtest.h"
#include "policy/policy.h"

namespace crowdrl::policy {
namespace {

v1::RunConfig Config(const std::vector<std::string>& overrides) {
  auto config = LoadRunConfig("", overrides);
  EXPECT_TRUE(config.ok()) << config.status();
  return *config;
}

// Real observations of `n` consecutive steps of one env.
torch::Tensor Observations(const v1::RunConfig& config, uint32_t seed, int n) {
  env::CrowdEnv env(ToEnvParams(config.env()), ToRewardParams(config.reward()));
  env.Reset(seed);
  std::vector<torch::Tensor> rows;
  for (int i = 0; i < n; ++i) {
    rows.push_back(torch::tensor(env.observation()));
    if (!env.done()) env.Step({0.3, 0.2});
  }
  return torch::stack(rows);
}

TEST(NetworksTest, CrowdNavNetworkHasThePublishedSize) {
  auto net = MakeNetwork(Config({"policy.kind=crowdnav"}));
  ASSERT_TRUE(net.ok());
  // CrowdNav++ selfAttn_merge_srnn with 12-float slots: about 2.5 M.
  EXPECT_EQ((*net)->ParameterCount(), 2502021);
  auto lite = MakeNetwork(Config({}));
  ASSERT_TRUE(lite.ok());
  EXPECT_EQ((*lite)->ParameterCount(), 163077);
  auto dsrnn = MakeNetwork(Config({"policy.kind=dsrnn", "env.predictor=none"}));
  ASSERT_TRUE(dsrnn.ok());
  EXPECT_EQ((*dsrnn)->dims().attn_size, 0);
  EXPECT_EQ((*dsrnn)->dims().slot_size, 2);
}

TEST(NetworksTest, ChangingAMaskedSlotDoesNotChangeTheOutput) {
  for (const char* kind : {"lite", "crowdnav", "dsrnn"}) {
    SCOPED_TRACE(kind);
    const v1::RunConfig config = Config({std::string("policy.kind=") + kind});
    auto net = MakeNetwork(config);
    ASSERT_TRUE(net.ok());
    const int slot = SlotSizeFor(config.env());
    torch::Tensor obs = Observations(config, 1425, 6);
    const int h = HumanSlots(static_cast<int>(obs.size(1)), slot);
    const torch::Tensor hidden = torch::zeros({6, (*net)->dims().gru_hidden});
    const torch::Tensor starts = torch::ones({6});
    const ActorCriticOutput a = (*net)->Forward(obs, hidden, starts);
    // Overwrite every slot past the visible count with other numbers.
    torch::Tensor changed = obs.clone();
    int overwritten = 0;
    for (int64_t r = 0; r < obs.size(0); ++r) {
      const int visible = static_cast<int>(obs[r][obs.size(1) - 1].item<float>());
      ASSERT_GE(visible, 1) << "test needs a visible human";
      for (int s = visible; s < h; ++s) {
        changed[r].slice(0, 9 + s * slot, 9 + (s + 1) * slot).fill_(-3.5f + s);
        ++overwritten;
      }
    }
    ASSERT_GT(overwritten, 0);
    const ActorCriticOutput b = (*net)->Forward(changed, hidden, starts);
    EXPECT_TRUE(torch::equal(a.mean, b.mean));
    EXPECT_TRUE(torch::equal(a.value, b.value));
    // A visible slot does change it.
    torch::Tensor visible_changed = obs.clone();
    visible_changed.slice(1, 9, 11).add_(0.5f);
    EXPECT_FALSE(torch::equal(a.mean, (*net)->Forward(visible_changed, hidden, starts).mean));
  }
}

// Rows with different visible counts batched together (one packing, one
// slot truncation) give what each row gives alone: the packed encoder keeps
// every slot with its own sample.
TEST(NetworksTest, BatchedForwardMatchesOneRowAtATime) {
  for (const char* kind : {"lite", "crowdnav", "dsrnn"}) {
    SCOPED_TRACE(kind);
    const v1::RunConfig config = Config({std::string("policy.kind=") + kind});
    auto net = MakeNetwork(config);
    ASSERT_TRUE(net.ok());
    // Rows of two episodes: visible counts differ across rows.
    const torch::Tensor obs =
        torch::cat({Observations(config, 1425, 4), Observations(config, 1430, 4)});
    const int64_t n = obs.size(0);
    const torch::Tensor hidden = torch::randn({n, (*net)->dims().gru_hidden});
    const torch::Tensor starts = torch::zeros({n});
    const ActorCriticOutput all = (*net)->Forward(obs, hidden, starts);
    std::set<float> visible_counts;
    for (int64_t r = 0; r < n; ++r) {
      visible_counts.insert(obs[r][obs.size(1) - 1].item<float>());
      const ActorCriticOutput one =
          (*net)->Forward(obs.slice(0, r, r + 1), hidden.slice(0, r, r + 1),
                          starts.slice(0, r, r + 1));
      EXPECT_TRUE(torch::allclose(all.mean[r], one.mean[0], 1e-5, 1e-6)) << "row " << r;
      EXPECT_TRUE(torch::allclose(all.value[r], one.value[0], 1e-5, 1e-6)) << "row " << r;
      EXPECT_TRUE(torch::allclose(all.hidden[r], one.hidden[0], 1e-5, 1e-6)) << "row " << r;
    }
    EXPECT_GE(visible_counts.size(), 2u) << "the rows should differ in visible humans";
  }
}

// Step (the inference path Act runs) computes Forward's function for one
// step: every kind, rows with different numbers of visible humans, a row
// with none visible (the dummy slot), episode starts, no human slots at all.
TEST(NetworksTest, StepMatchesForward) {
  for (const char* kind : {"lite", "crowdnav", "dsrnn"}) {
    for (int humans : {20, 5, 0}) {
      SCOPED_TRACE(absl::StrCat(kind, ", ", humans, " humans"));
      const v1::RunConfig config =
          Config({std::string("policy.kind=") + kind, absl::StrCat("env.human_num=", humans)});
      auto net = MakeNetwork(config);
      ASSERT_TRUE(net.ok());
      torch::Tensor obs =
          torch::cat({Observations(config, 1425, 3), Observations(config, 1431, 3)});
      const int64_t n = obs.size(0);
      const int64_t slots = HumanSlots(static_cast<int>(obs.size(1)), (*net)->dims().slot_size);
      // Row 2 sees nobody (its mask, after the robot's 9 numbers and the slots).
      const int64_t mask_at = 9 + slots * (*net)->dims().slot_size;
      if (slots > 0) obs[2].slice(0, mask_at, mask_at + slots).zero_();
      const torch::Tensor hidden = torch::randn({n, (*net)->dims().gru_hidden});
      const torch::Tensor starts = torch::tensor({1.0f, 0.0f, 0.0f, 1.0f, 0.0f, 1.0f});
      torch::NoGradGuard no_grad;
      const ActorCriticOutput forward = (*net)->Forward(obs, hidden, starts);
      const ActorCriticOutput step = (*net)->Step(obs, hidden, starts);
      ASSERT_EQ(step.mean.sizes(), forward.mean.sizes());
      ASSERT_EQ(step.value.sizes(), forward.value.sizes());
      ASSERT_EQ(step.hidden.sizes(), forward.hidden.sizes());
      EXPECT_TRUE(torch::allclose(step.mean, forward.mean, 1e-4, 1e-5))
          << step.mean << forward.mean;
      EXPECT_TRUE(torch::allclose(step.value, forward.value, 1e-4, 1e-5));
      EXPECT_TRUE(torch::allclose(step.hidden, forward.hidden, 1e-4, 1e-5));
    }
  }
}

TEST(NetworksTest, GruStateResetsAtEpisodeStarts) {
  const v1::RunConfig config = Config({});
  auto net = MakeNetwork(config);
  ASSERT_TRUE(net.ok());
  const torch::Tensor obs = Observations(config, 1426, 1);
  const torch::Tensor zero = torch::zeros({1, 128});
  const torch::Tensor other = torch::randn({1, 128});
  const ActorCriticOutput fresh = (*net)->Forward(obs, zero, torch::zeros({1}));
  // At an episode start the carried state is ignored...
  EXPECT_TRUE(torch::equal((*net)->Forward(obs, other, torch::ones({1})).mean, fresh.mean));
  // ...elsewhere it matters.
  EXPECT_FALSE(torch::equal((*net)->Forward(obs, other, torch::zeros({1})).mean, fresh.mean));
  // In a sequence, a start in the middle cuts the dependence on earlier steps.
  const torch::Tensor seq = Observations(config, 1426, 4);
  const torch::Tensor starts = torch::tensor({1.0f, 0.0f, 1.0f, 0.0f});
  torch::Tensor perturbed = seq.clone();
  perturbed[0].slice(0, 0, 2).add_(1.0f);  // robot position of step 0
  const auto a = (*net)->Forward(seq, zero, starts);
  const auto b = (*net)->Forward(perturbed, zero, starts);
  EXPECT_FALSE(torch::equal(a.mean[1], b.mean[1]));
  EXPECT_TRUE(torch::equal(a.mean.slice(0, 2, 4), b.mean.slice(0, 2, 4)));
}

TEST(NetworksTest, RunGruMatchesTheLibTorchCell) {
  torch::manual_seed(3);
  torch::nn::GRUCell cell(5, 7);
  const torch::Tensor x = torch::randn({4, 3, 5});
  const torch::Tensor h0 = torch::randn({3, 7});
  torch::Tensor starts = torch::zeros({4, 3});
  starts[2][1] = 1.0f;
  const torch::Tensor ours = RunGru(cell, x, h0, starts);
  torch::Tensor h = h0;
  for (int t = 0; t < 4; ++t) {
    h = cell->forward(x[t], h * (1.0f - starts[t]).unsqueeze(-1));
    EXPECT_TRUE(torch::allclose(ours[t], h, 1e-5, 1e-6)) << "step " << t;
  }
}

TEST(NetworksTest, WorksWithAnyNumberOfHumanSlots) {
  const v1::RunConfig trained = Config({});
  auto net = MakeNetwork(trained);
  ASSERT_TRUE(net.ok());
  for (int humans : {0, 10, 30}) {
    const v1::RunConfig config = Config({"env.human_num=" + std::to_string(humans)});
    const torch::Tensor obs = Observations(config, 1430, 3);
    const ActorCriticOutput out =
        (*net)->Forward(obs, torch::zeros({3, 128}), torch::ones({3}));
    EXPECT_TRUE(torch::isfinite(out.mean).all().item<bool>()) << humans;
    EXPECT_EQ(out.value.size(0), 3);
  }
}

TEST(NetworksTest, GaussianLogProbAndEntropyMatchTheFormula) {
  const torch::Tensor mean = torch::tensor({{0.5f, -1.0f}});
  const torch::Tensor log_std = torch::tensor({0.1f, -0.2f});
  const torch::Tensor action = torch::tensor({{0.0f, 0.0f}});
  double expected = 0.0;
  const double mu[2] = {0.5, -1.0}, ls[2] = {0.1, -0.2};
  for (int i = 0; i < 2; ++i) {
    const double z = (0.0 - mu[i]) / std::exp(ls[i]);
    expected += -0.5 * z * z - ls[i] - 0.5 * std::log(2 * M_PI);
  }
  EXPECT_NEAR(GaussianLogProb(mean, log_std, action).item<double>(), expected, 1e-5);
  EXPECT_NEAR(GaussianEntropy(log_std, 1).item<double>(),
              (0.1 - 0.2) + 2 * 0.5 * (1 + std::log(2 * M_PI)), 1e-5);
}

}  // namespace
}  // namespace crowdrl::policy
