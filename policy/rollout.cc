#include "policy/rollout.h"

#include <ATen/CPUGeneratorImpl.h>

#include <chrono>

#include "policy/policy.h"
#include "common/stopwatch.h"

namespace crowdrl::policy {
namespace {

using Clock = SteadyClock;

}  // namespace

RolloutBatch ConcatEnvs(const std::vector<RolloutBatch>& parts) {
  if (parts.size() == 1) return parts[0];
  auto cat = [&parts](torch::Tensor RolloutBatch::*field, int64_t dim) {
    std::vector<torch::Tensor> ts;
    ts.reserve(parts.size());
    for (const RolloutBatch& p : parts) ts.push_back(p.*field);
    return torch::cat(ts, dim);
  };
  RolloutBatch b;
  b.obs = cat(&RolloutBatch::obs, 1);
  b.starts = cat(&RolloutBatch::starts, 1);
  b.hidden0 = cat(&RolloutBatch::hidden0, 0);
  b.actions = cat(&RolloutBatch::actions, 1);
  b.log_probs = cat(&RolloutBatch::log_probs, 1);
  b.values = cat(&RolloutBatch::values, 1);
  b.rewards = cat(&RolloutBatch::rewards, 1);
  b.dones = cat(&RolloutBatch::dones, 1);
  b.bootstrap_value = cat(&RolloutBatch::bootstrap_value, 0);
  b.bootstrap_obs = cat(&RolloutBatch::bootstrap_obs, 0);
  return b;
}

RolloutBatch FirstEnvs(const RolloutBatch& batch, int64_t count) {
  RolloutBatch b;
  b.obs = batch.obs.slice(1, 0, count);
  b.starts = batch.starts.slice(1, 0, count);
  b.hidden0 = batch.hidden0.slice(0, 0, count);
  b.actions = batch.actions.slice(1, 0, count);
  b.log_probs = batch.log_probs.slice(1, 0, count);
  b.values = batch.values.slice(1, 0, count);
  b.rewards = batch.rewards.slice(1, 0, count);
  b.dones = batch.dones.slice(1, 0, count);
  b.bootstrap_value = batch.bootstrap_value.slice(0, 0, count);
  b.bootstrap_obs = batch.bootstrap_obs.slice(0, 0, count);
  return b;
}

uint64_t SamplingSeed(uint32_t run_seed, uint32_t stream) {
  // Distinct per (run seed, stream); the constant spreads the bits.
  return (static_cast<uint64_t>(run_seed) << 32 | stream) * 0x9E3779B97F4A7C15ULL + 1;
}

RolloutCollector::RolloutCollector(env::EnvBatch* envs, int gru_hidden,
                                   uint64_t sampling_seed)
    : envs_(envs),
      generator_(at::make_generator<at::CPUGeneratorImpl>(sampling_seed)),
      hidden_(torch::zeros({envs->size(), gru_hidden})),
      starts_(torch::ones({envs->size()})) {}

RolloutBatch RolloutCollector::Collect(ActorCritic& net, int64_t steps, RolloutInfo* info) {
  const int64_t envs = envs_->size();
  const int64_t dim = envs_->observation_size();
  RolloutBatch b;
  b.obs = torch::empty({steps, envs, dim});
  b.starts = torch::empty({steps, envs});
  b.hidden0 = hidden_.clone();
  b.actions = torch::empty({steps, envs, 2});
  b.log_probs = torch::empty({steps, envs});
  b.values = torch::empty({steps, envs});
  b.rewards = torch::empty({steps, envs});
  b.dones = torch::empty({steps, envs});
  net->eval();
  std::vector<double> actions(2 * envs);
  auto current_obs = [&]() {
    return torch::from_blob(const_cast<float*>(envs_->observations().data()), {envs, dim},
                            torch::kFloat32);
  };
  for (int64_t t = 0; t < steps; ++t) {
    b.obs[t].copy_(current_obs());
    b.starts[t].copy_(starts_);
    Clock::time_point tick = Clock::now();
    const ActResult r = Act(net, b.obs[t], hidden_, starts_, /*deterministic=*/false,
                            &generator_);
    const double inference_s = SecondsSince(tick);
    info->inference_seconds += inference_s;
    info->inference_call_seconds.push_back(inference_s);
    hidden_ = r.hidden;
    b.actions[t].copy_(r.action);
    b.log_probs[t].copy_(r.log_prob);
    b.values[t].copy_(r.value);
    const auto a = r.action.accessor<float, 2>();
    for (int64_t i = 0; i < envs; ++i) {
      actions[2 * i] = a[i][0];
      actions[2 * i + 1] = a[i][1];
    }
    tick = Clock::now();
    envs_->Step(actions.data());
    const double step_s = SecondsSince(tick);
    info->env_seconds += step_s;
    info->env_step_seconds.push_back(step_s);
    const torch::Tensor rewards_t = b.rewards[t], dones_t = b.dones[t];
    auto rewards = rewards_t.accessor<float, 1>();
    auto dones = dones_t.accessor<float, 1>();
    for (int64_t i = 0; i < envs; ++i) {
      rewards[i] = envs_->rewards()[i];
      dones[i] = static_cast<float>(envs_->dones()[i]);
      const env::StepResult& s = envs_->results()[i];
      info->term_sums += s.terms;
      info->risk_sum += s.risk;
    }
    starts_ = b.dones[t].clone();
  }
  // V of the observation after the last step; hidden_ and starts_ stay as
  // they are for the next rollout.
  b.bootstrap_obs = current_obs().clone();
  const Clock::time_point tick = Clock::now();
  b.bootstrap_value =
      Act(net, b.bootstrap_obs, hidden_, starts_, /*deterministic=*/true, nullptr).value;
  const double bootstrap_s = SecondsSince(tick);
  info->inference_seconds += bootstrap_s;
  info->inference_call_seconds.push_back(bootstrap_s);
  std::vector<env::EpisodeSummary> finished = envs_->TakeFinished();
  info->finished.insert(info->finished.end(), finished.begin(), finished.end());
  return b;
}

}  // namespace crowdrl::policy
