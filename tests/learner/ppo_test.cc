// Tests for learner/ppo.h: GAE and the PPO loss against hand-computed values,
// and one real update on collected data.
#include "learner/ppo.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "absl/strings/str_cat.h"
#include "config/config.h"
#include "gtest/gtest.h"
#include "learner/local_trainer.h"
#include "policy/matmul.h"
#include "policy/policy.h"

namespace crowdrl::learner {
namespace {

TEST(GaeTest, MatchesHandComputedValues) {
  // One env, three steps, the episode ends at step 1 (a timeout counts too).
  const torch::Tensor rewards = torch::tensor({{1.0f}, {2.0f}, {3.0f}});
  const torch::Tensor values = torch::tensor({{0.5f}, {1.0f}, {1.5f}});
  const torch::Tensor dones = torch::tensor({{0.0f}, {1.0f}, {0.0f}});
  const torch::Tensor bootstrap = torch::tensor({2.0f});
  const double g = 0.9, l = 0.8;
  const Advantages a = ComputeGae(rewards, values, dones, bootstrap, g, l);
  // t = 2: delta = 3 + 0.9 * 2 - 1.5 = 3.3
  const double a2 = 3.3;
  // t = 1: terminal, delta = 2 - 1 = 1, no bootstrap through the done
  const double a1 = 1.0;
  // t = 0: delta = 1 + 0.9 * 1 - 0.5 = 1.4; A = 1.4 + 0.9 * 0.8 * 1
  const double a0 = 1.4 + g * l * a1;
  EXPECT_NEAR(a.advantages[2][0].item<double>(), a2, 1e-6);
  EXPECT_NEAR(a.advantages[1][0].item<double>(), a1, 1e-6);
  EXPECT_NEAR(a.advantages[0][0].item<double>(), a0, 1e-6);
  EXPECT_NEAR(a.returns[0][0].item<double>(), a0 + 0.5, 1e-6);
  EXPECT_NEAR(a.returns[2][0].item<double>(), a2 + 1.5, 1e-6);
}

TEST(GaeTest, LambdaOneGivesDiscountedReturns) {
  const torch::Tensor rewards = torch::tensor({{1.0f}, {1.0f}});
  const torch::Tensor values = torch::zeros({2, 1});
  const torch::Tensor dones = torch::zeros({2, 1});
  const Advantages a = ComputeGae(rewards, values, dones, torch::tensor({4.0f}), 0.5, 1.0);
  EXPECT_NEAR(a.returns[1][0].item<double>(), 1 + 0.5 * 4, 1e-6);
  EXPECT_NEAR(a.returns[0][0].item<double>(), 1 + 0.5 * 1 + 0.25 * 4, 1e-6);
}

TEST(PpoLossTest, TermsMatchIndependentFormula) {
  v1::PpoConfig c;
  c.set_clip_param(0.2);
  c.set_value_loss_coef(0.5);
  c.set_entropy_coef(0.01);
  c.set_max_ratio(10.0);
  c.set_clip_value_loss(true);
  const std::vector<float> logp = {0.0f, -0.5f, 0.3f, 4.0f};
  const std::vector<float> old_logp = {0.1f, -0.4f, 0.0f, 0.0f};
  const std::vector<float> adv = {1.0f, -2.0f, 0.5f, 1.0f};
  const std::vector<float> v = {0.0f, 1.0f, 2.0f, 0.5f};
  const std::vector<float> old_v = {0.1f, 0.5f, 2.5f, 0.5f};
  const std::vector<float> ret = {1.0f, 0.0f, 2.0f, 0.4f};
  const std::vector<float> ent = {1.2f, 1.2f, 1.2f, 1.2f};
  const LossTerms l = ComputePpoLoss(torch::tensor(logp), torch::tensor(old_logp),
                                     torch::tensor(adv), torch::tensor(v), torch::tensor(old_v),
                                     torch::tensor(ret), torch::tensor(ent), c);
  double policy = 0, value = 0, kl = 0, clipped = 0;
  for (int i = 0; i < 4; ++i) {
    const double raw = std::exp(logp[i] - old_logp[i]);
    const double r = std::min(raw, 10.0);  // clamped before clipping
    const double rc = std::max(0.8, std::min(1.2, r));
    policy += -std::min(r * adv[i], rc * adv[i]);
    const double vc = old_v[i] + std::max(-0.2, std::min(0.2, double(v[i] - old_v[i])));
    value += 0.5 * std::max(std::pow(v[i] - ret[i], 2), std::pow(vc - ret[i], 2));
    kl += (raw - 1) - std::log(raw);
    clipped += std::fabs(raw - 1) > 0.2;
  }
  policy /= 4;
  value /= 4;
  EXPECT_NEAR(l.policy_loss.item<double>(), policy, 1e-5);
  EXPECT_NEAR(l.value_loss.item<double>(), value, 1e-5);
  EXPECT_NEAR(l.entropy.item<double>(), 1.2, 1e-6);
  EXPECT_NEAR(l.total.item<double>(), 0.5 * value + policy - 0.01 * 1.2, 1e-5);
  EXPECT_NEAR(l.approx_kl.item<double>(), kl / 4, 1e-4);
  EXPECT_NEAR(l.clip_fraction.item<double>(), clipped / 4, 1e-6);
}

// A behaviour log-probability far below the current one (a log-ratio of 200)
// overflowed exp to inf; the clamp's zero gradient times inf made the whole
// gradient NaN. Clamping the log-ratio first gives the same loss, finite.
TEST(PpoLossTest, AHugeLogRatioGivesTheClampedLossAndAFiniteGradient) {
  v1::PpoConfig c;
  c.set_clip_param(0.2);
  c.set_value_loss_coef(0.5);
  c.set_max_ratio(10.0);
  c.set_clip_value_loss(true);
  const torch::Tensor logp = torch::tensor(std::vector<float>{-1.0f, -1.0f}).requires_grad_();
  const torch::Tensor old_logp = torch::tensor(std::vector<float>{-201.0f, -1.0f});
  const torch::Tensor adv = torch::tensor(std::vector<float>{-1.0f, 0.5f});
  const torch::Tensor v = torch::tensor(std::vector<float>{0.0f, 0.0f}).requires_grad_();
  const torch::Tensor zeros = torch::zeros({2});
  const LossTerms l = ComputePpoLoss(logp, old_logp, adv, v, zeros, zeros, zeros, c);
  // Sample 0: ratio min(e^200, 10) = 10, A = -1: min(-10, 1.2 * -1) = -10.
  // Sample 1: ratio 1, A = 0.5: 0.5. policy loss = -(-10 + 0.5) / 2.
  EXPECT_NEAR(l.policy_loss.item<double>(), 4.75, 1e-6);
  EXPECT_TRUE(std::isfinite(l.approx_kl.item<double>()));
  l.total.backward();
  EXPECT_TRUE(torch::isfinite(logp.grad()).all().item<bool>()) << logp.grad();
  EXPECT_EQ(logp.grad()[0].item<float>(), 0.0f);  // clamped: no gradient, as before
  EXPECT_NEAR(logp.grad()[1].item<float>(), -0.25f, 1e-6);  // -A * ratio / 2
}

TEST(PpoLearnerTest, OneUpdateOnCollectedDataIsFiniteAndMovesTheWeights) {
  auto config = LoadRunConfig("", {"ppo.num_envs=4", "ppo.num_steps=8", "ppo.epochs=2",
                                   "ppo.minibatches=2", "ppo.lr=1e-3", "env.human_num=5"});
  ASSERT_TRUE(config.ok()) << config.status();
  auto trainer = LocalTrainer::Create(*config);
  ASSERT_TRUE(trainer.ok()) << trainer.status();
  const torch::Tensor before = (*trainer)->ppo().net()->parameters()[0].clone();
  const PpoStats s = (*trainer)->Iterate();
  for (double x : {s.policy_loss, s.value_loss, s.entropy, s.approx_kl, s.clip_fraction,
                   s.grad_norm, s.explained_variance}) {
    EXPECT_TRUE(std::isfinite(x));
  }
  EXPECT_GE(s.clip_fraction, 0.0);
  EXPECT_LE(s.clip_fraction, 1.0);
  EXPECT_GT(s.grad_norm, 0.0);
  EXPECT_DOUBLE_EQ(s.lr, 1e-3);
  EXPECT_GT(s.samples_per_second, 0.0);
  EXPECT_FALSE(torch::equal(before, (*trainer)->ppo().net()->parameters()[0]));
  EXPECT_EQ((*trainer)->counters().env_steps, 32);
  EXPECT_EQ((*trainer)->counters().updates, 1);
}

TEST(PpoLearnerTest, TwoUpdateThreadsGiveTheSameUpdateAsOne) {
  auto config = LoadRunConfig("", {"ppo.num_envs=8", "ppo.num_steps=10", "ppo.epochs=2",
                                   "ppo.minibatches=2", "ppo.lr=1e-3", "env.human_num=5",
                                   "ppo.update_threads=1"});
  ASSERT_TRUE(config.ok()) << config.status();
  auto trainer = LocalTrainer::Create(*config);
  ASSERT_TRUE(trainer.ok()) << trainer.status();
  const RolloutBatch batch = (*trainer)->Collect();
  // Two learners from the same weights and seed, 1 and 2 threads.
  auto make = [&](int threads) {
    auto net = policy::MakeNetwork(*config);
    EXPECT_TRUE(net.ok());
    return std::make_unique<PpoLearner>(*net, config->ppo(), config->seed(), threads);
  };
  auto one = make(1);
  auto two = make(2);
  EXPECT_EQ(one->threads(), 1);
  EXPECT_EQ(two->threads(), 2);
  const PpoStats a = one->Update(batch);
  const PpoStats b = two->Update(batch);
  // The same loss: shards weighted by their share of the minibatch; only the
  // order of float sums differs.
  EXPECT_NEAR(a.policy_loss, b.policy_loss, 1e-5);
  EXPECT_NEAR(a.value_loss, b.value_loss, 1e-5 * std::max(1.0, std::abs(a.value_loss)));
  EXPECT_NEAR(a.entropy, b.entropy, 1e-6);
  EXPECT_NEAR(a.grad_norm, b.grad_norm, 1e-4 * std::max(1.0, a.grad_norm));
  const auto pa = one->net()->parameters();
  const auto pb = two->net()->parameters();
  ASSERT_EQ(pa.size(), pb.size());
  for (size_t i = 0; i < pa.size(); ++i) {
    EXPECT_TRUE(torch::allclose(pa[i], pb[i], 1e-4, 1e-6))
        << "parameter " << i << ": max difference " << (pa[i] - pb[i]).abs().max();
  }
  // And the update moved the weights (the comparison is not vacuous).
  auto fresh = make(1);
  EXPECT_FALSE(torch::allclose(fresh->net()->parameters()[0], pa[0]));
}

// ppo.matmul_precision bf16 (policy/matmul.h): the same seed gives the same
// update bit for bit, at 2 update threads too; it is close to the float32
// update and not equal to it (the rounding happened).
TEST(PpoLearnerTest, Bf16UpdatesAreReproducibleAndCloseToFloat32) {
  if (!policy::OneDnnHasBf16() ||
      policy::ActiveMatmulBackend() != policy::MatmulBackend::kOneDnn) {
    GTEST_SKIP() << "no bf16 products here (" << policy::MatmulDescription() << ")";
  }
  auto config = LoadRunConfig("", {"ppo.num_envs=8", "ppo.num_steps=10", "ppo.epochs=2",
                                   "ppo.minibatches=2", "ppo.lr=1e-3", "env.human_num=5",
                                   "ppo.matmul_precision=bf16"});
  ASSERT_TRUE(config.ok()) << config.status();
  auto trainer = LocalTrainer::Create(*config);
  ASSERT_TRUE(trainer.ok()) << trainer.status();
  const RolloutBatch batch = (*trainer)->Collect();
  auto make = [&](v1::PpoConfig::MatmulPrecision precision, int threads) {
    auto net = policy::MakeNetwork(*config);
    EXPECT_TRUE(net.ok());
    v1::PpoConfig ppo = config->ppo();
    ppo.set_matmul_precision(precision);
    return std::make_unique<PpoLearner>(*net, ppo, config->seed(), threads);
  };
  for (const int threads : {1, 2}) {
    SCOPED_TRACE(absl::StrCat(threads, " update threads"));
    auto first = make(v1::PpoConfig::BF16, threads);
    auto second = make(v1::PpoConfig::BF16, threads);
    auto f32 = make(v1::PpoConfig::F32, threads);
    const int64_t bf16_before = policy::GetMatmulCounters().onednn_bf16;
    const PpoStats a = first->Update(batch);
    EXPECT_GT(policy::GetMatmulCounters().onednn_bf16, bf16_before);
    const PpoStats b = second->Update(batch);
    const PpoStats c = f32->Update(batch);
    EXPECT_EQ(a.policy_loss, b.policy_loss);
    EXPECT_EQ(a.value_loss, b.value_loss);
    EXPECT_NEAR(a.value_loss, c.value_loss, 0.02 * std::max(1.0, std::abs(c.value_loss)));
    EXPECT_NEAR(a.grad_norm, c.grad_norm, 0.05 * std::max(1.0, c.grad_norm));
    const auto pa = first->net()->parameters();
    const auto pb = second->net()->parameters();
    const auto pc = f32->net()->parameters();
    const auto p0 = make(v1::PpoConfig::F32, threads)->net()->parameters();
    std::vector<torch::Tensor> da, dc;
    for (size_t i = 0; i < pa.size(); ++i) {
      EXPECT_TRUE(torch::equal(pa[i], pb[i])) << "parameter " << i;
      da.push_back((pa[i] - p0[i]).flatten());
      dc.push_back((pc[i] - p0[i]).flatten());
    }
    // The weights' change: Adam's steps are about lr each, so elements with
    // tiny gradients may step differently; the update as a whole agrees.
    const torch::Tensor bf16_step = torch::cat(da), f32_step = torch::cat(dc);
    const double cosine =
        (bf16_step * f32_step).sum().item<double>() /
        (bf16_step.norm().item<double>() * f32_step.norm().item<double>());
    EXPECT_GT(cosine, 0.95);
    EXPECT_FALSE(torch::equal(bf16_step, f32_step));
    RecordProperty(absl::StrCat("cosine_", threads), absl::StrCat(cosine));
  }
}

// A batch that makes the loss non-finite (a value of 3e38 overflows the
// advantage normalisation) is not trained on: weights and Adam's moments
// stay bit-identical and the stats say why; the next clean update trains.
TEST(PpoLearnerTest, ANonFiniteUpdateIsUndoneAndSaysSo) {
  auto config = LoadRunConfig("", {"ppo.num_envs=4", "ppo.num_steps=8", "ppo.epochs=2",
                                   "ppo.minibatches=2", "ppo.lr=1e-3", "env.human_num=5"});
  ASSERT_TRUE(config.ok()) << config.status();
  auto trainer = LocalTrainer::Create(*config);
  ASSERT_TRUE(trainer.ok()) << trainer.status();
  PpoLearner& ppo = (*trainer)->ppo();
  const RolloutBatch clean = (*trainer)->Collect();
  ASSERT_FALSE(ppo.Update(clean).skipped);  // Adam has moments now
  auto copy_all = [&] {
    std::vector<torch::Tensor> out;
    for (const torch::Tensor& p : ppo.net()->parameters()) out.push_back(p.detach().clone());
    for (const auto& [key, state] : ppo.optimizer().state()) {
      const auto& adam = static_cast<const torch::optim::AdamParamState&>(*state);
      out.push_back(adam.exp_avg().clone());
      out.push_back(adam.exp_avg_sq().clone());
      out.push_back(torch::tensor(adam.step()));
    }
    return out;
  };
  const std::vector<torch::Tensor> before = copy_all();
  RolloutBatch poisoned = clean;
  poisoned.values = clean.values.clone();
  poisoned.values[3][1] = 3e38f;
  const PpoStats s = ppo.Update(poisoned);
  EXPECT_TRUE(s.skipped);
  EXPECT_NE(s.skip_reason.find("epoch 0 minibatch"), std::string::npos) << s.skip_reason;
  const std::vector<torch::Tensor> after = copy_all();
  ASSERT_EQ(before.size(), after.size());
  for (size_t i = 0; i < before.size(); ++i) {
    EXPECT_TRUE(torch::equal(before[i], after[i])) << "tensor " << i << " changed";
  }
  const PpoStats next = ppo.Update(clean);
  EXPECT_FALSE(next.skipped);
  EXPECT_TRUE(std::isfinite(next.policy_loss));
  EXPECT_FALSE(torch::equal(before[0], ppo.net()->parameters()[0]));
}

TEST(PpoLearnerTest, UpdateThreadsDefaultToEveryCoreInSyncModeOnly) {
  v1::PpoConfig c;
  EXPECT_EQ(UpdateThreads(c, /*sync_mode=*/false), 1);
  EXPECT_GE(UpdateThreads(c, /*sync_mode=*/true), 1);
  c.set_update_threads(3);
  EXPECT_EQ(UpdateThreads(c, false), 3);
  EXPECT_EQ(UpdateThreads(c, true), 3);
}

TEST(PpoLearnerTest, LinearLearningRateDecay) {
  auto config = LoadRunConfig("", {"ppo.linear_lr_decay=true", "ppo.total_env_steps=1000",
                                   "ppo.lr=0.001"});
  ASSERT_TRUE(config.ok());
  auto trainer = LocalTrainer::Create(*config);
  ASSERT_TRUE(trainer.ok());
  EXPECT_DOUBLE_EQ((*trainer)->ppo().LearningRate(0), 0.001);
  EXPECT_DOUBLE_EQ((*trainer)->ppo().LearningRate(250), 0.00075);
  EXPECT_DOUBLE_EQ((*trainer)->ppo().LearningRate(5000), 0.0);
}

// A 1000-step run on a 4000-step run's schedule: at 250 steps the lr is
// 1 - 250/4000 of the start, at the run's end 3/4 of it.
TEST(PpoLearnerTest, LearningRateDecayOverAnotherBudget) {
  auto config = LoadRunConfig("", {"ppo.linear_lr_decay=true", "ppo.total_env_steps=1000",
                                   "ppo.lr_decay_env_steps=4000", "ppo.lr=0.001"});
  ASSERT_TRUE(config.ok()) << config.status();
  auto trainer = LocalTrainer::Create(*config);
  ASSERT_TRUE(trainer.ok());
  EXPECT_DOUBLE_EQ((*trainer)->ppo().LearningRate(0), 0.001);
  EXPECT_DOUBLE_EQ((*trainer)->ppo().LearningRate(250), 0.001 * (1.0 - 250.0 / 4000.0));
  EXPECT_DOUBLE_EQ((*trainer)->ppo().LearningRate(1000), 0.00075);
  EXPECT_DOUBLE_EQ((*trainer)->ppo().LearningRate(8000), 0.0);
  EXPECT_EQ(LoadRunConfig("", {"ppo.lr_decay_env_steps=-1"}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace crowdrl::learner
