// A small run layout for the hub and server tests: T 4, K 2, 3 humans,
// G 5, version 3, queue of 3; well-formed chunks and register requests.
#ifndef CROWDRL_TESTS_LEARNER_HUB_FIXTURES_H_
#define CROWDRL_TESTS_LEARNER_HUB_FIXTURES_H_

#include <string>
#include <vector>

#include "common/tensor_codec.h"
#include "config/config.h"
#include "config/env_params.h"
#include "env/crowd_env.h"
#include "env/seeds.h"
#include "gtest/gtest.h"
#include "learner/hub.h"
#include "tests/tensor_fill.h"

namespace crowdrl::learner {

inline v1::RunConfig TestConfig() {
  auto c = LoadRunConfig("", {"env.human_num=3", "ppo.num_steps=4",
                              "distributed.envs_per_actor=2", "distributed.queue_capacity=3"});
  EXPECT_TRUE(c.ok()) << c.status();
  return *c;
}

inline HubOptions Options() {
  HubOptions o;
  o.config = TestConfig();
  o.obs_dim = env::CrowdEnv::ObservationSize(ToEnvParams(o.config.env()));
  o.gru_hidden = 5;
  o.max_envs_per_actor = env::kMaxEnvsPerActor;
  o.initial_version = 3;
  return o;
}

inline v1::TrajectoryChunk Chunk(const HubOptions& o, const v1::Lease& lease, int64_t sequence,
                          int64_t version) {
  const int64_t t = o.config.ppo().num_steps(), k = lease.num_envs(), d = o.obs_dim;
  v1::TrajectoryChunk c;
  c.set_actor_slot(lease.actor_slot());
  c.set_lease_id(lease.lease_id());
  c.set_sequence(sequence);
  c.set_policy_version(version);
  const auto fill = testing::FillFloatTensor;
  fill({t, k, d}, 0.5f, c.mutable_observations());
  fill({t, k}, 1.0f, c.mutable_starts());
  fill({k, o.gru_hidden}, 0.0f, c.mutable_initial_hidden());
  fill({t, k, 2}, -0.25f, c.mutable_actions());
  fill({t, k}, -1.0f, c.mutable_log_probs());
  fill({t, k}, 0.1f, c.mutable_values());
  fill({t, k}, 0.01f, c.mutable_rewards());
  fill({t, k}, 0.0f, c.mutable_dones());
  fill({k}, 0.2f, c.mutable_bootstrap_value());
  fill({k, d}, 0.5f, c.mutable_bootstrap_observation());
  return c;
}

inline v1::RegisterRequest Request(const std::string& id, int envs = 0) {
  v1::RegisterRequest r;
  r.set_actor_id(id);
  r.set_num_envs(envs);
  return r;
}

}  // namespace crowdrl::learner

#endif  // CROWDRL_TESTS_LEARNER_HUB_FIXTURES_H_
