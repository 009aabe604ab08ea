#include "policy/chunk_codec.h"

#include <vector>

#include "common/tensor_codec.h"

namespace crowdrl::policy {
namespace {

void Encode(const torch::Tensor& t, v1::Tensor* out) {
  const torch::Tensor c = t.contiguous().to(torch::kFloat32);
  const std::vector<int64_t> shape(c.sizes().begin(), c.sizes().end());
  EncodeFloatTensor(c.data_ptr<float>(), shape, out);
}

torch::Tensor Decode(const v1::Tensor& t) {
  const std::vector<int64_t> shape(t.shape().begin(), t.shape().end());
  torch::Tensor out = torch::empty(shape, torch::kFloat32);
  CopyFloats(t, out.data_ptr<float>());
  return out;
}

v1::EpisodeOutcome::Kind KindOf(env::Outcome outcome) {
  switch (outcome) {
    case env::Outcome::kReachGoal:
      return v1::EpisodeOutcome::KIND_REACH_GOAL;
    case env::Outcome::kCollision:
      return v1::EpisodeOutcome::KIND_COLLISION;
    case env::Outcome::kTimeout:
      return v1::EpisodeOutcome::KIND_TIMEOUT;
    default:
      return v1::EpisodeOutcome::KIND_UNSPECIFIED;
  }
}

}  // namespace

v1::EpisodeOutcome ToEpisodeOutcome(const env::EpisodeSummary& e) {
  v1::EpisodeOutcome o;
  o.set_kind(KindOf(e.outcome));
  o.set_seed(e.seed);
  o.set_steps(e.steps);
  o.set_episode_return(e.episode_return);
  o.set_navigation_time_s(e.nav_time);
  o.set_path_length_m(e.path_length);
  o.set_intrusion_steps(e.intrusion_steps);
  return o;
}

v1::TrajectoryChunk EncodeChunk(const RolloutBatch& b, const RolloutInfo& info) {
  v1::TrajectoryChunk c;
  Encode(b.obs, c.mutable_observations());
  Encode(b.starts, c.mutable_starts());
  Encode(b.hidden0, c.mutable_initial_hidden());
  Encode(b.actions, c.mutable_actions());
  Encode(b.log_probs, c.mutable_log_probs());
  Encode(b.values, c.mutable_values());
  Encode(b.rewards, c.mutable_rewards());
  Encode(b.dones, c.mutable_dones());
  Encode(b.bootstrap_value, c.mutable_bootstrap_value());
  Encode(b.bootstrap_obs, c.mutable_bootstrap_observation());
  v1::RewardTermSums* terms = c.mutable_reward_terms();
  terms->set_goal(info.term_sums.goal);
  terms->set_collision(info.term_sums.collision);
  terms->set_timeout(info.term_sums.timeout);
  terms->set_disc(info.term_sums.disc);
  terms->set_pred(info.term_sums.pred);
  terms->set_pot(info.term_sums.pot);
  terms->set_risk(info.risk_sum);
  for (const env::EpisodeSummary& e : info.finished) *c.add_episodes() = ToEpisodeOutcome(e);
  return c;
}

RolloutBatch DecodeChunk(const v1::TrajectoryChunk& c) {
  RolloutBatch b;
  b.obs = Decode(c.observations());
  b.starts = Decode(c.starts());
  b.hidden0 = Decode(c.initial_hidden());
  b.actions = Decode(c.actions());
  b.log_probs = Decode(c.log_probs());
  b.values = Decode(c.values());
  b.rewards = Decode(c.rewards());
  b.dones = Decode(c.dones());
  b.bootstrap_value = Decode(c.bootstrap_value());
  b.bootstrap_obs = Decode(c.bootstrap_observation());
  return b;
}

}  // namespace crowdrl::policy
