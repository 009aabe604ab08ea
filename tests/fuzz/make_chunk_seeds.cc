// Writes a seed corpus of chunks into DIR: serialized chunks for T 4, K 2,
// lease 1, slot 0, version 2 and the given D and G, one well-formed with
// episodes and variants spoiled one field at a time.
// Usage: make_chunk_seeds DIR [D G]   (default D 12, G 3: chunk_fuzzer)
// The committed corpora: tests/fuzz/corpus/chunk (make_chunk_seeds DIR) and
// tests/fuzz/corpus/learner (make_chunk_seeds DIR 36 128: learner_fuzzer's
// 2 humans with const_vel and lite's GRU).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "common/tensor_codec.h"
#include "crowdrl/v1/learner.pb.h"
#include "tests/tensor_fill.h"

namespace {

using crowdrl::v1::TrajectoryChunk;

using crowdrl::testing::FillFloatTensor;

int64_t d = 12, g = 3;  // set from the command line

TrajectoryChunk Good(int64_t sequence) {
  const int64_t t = 4, k = 2;
  TrajectoryChunk c;
  c.set_actor_slot(0);
  c.set_lease_id(1);
  c.set_sequence(sequence);
  c.set_policy_version(2);
  FillFloatTensor({t, k, d}, 0.5f, c.mutable_observations());
  FillFloatTensor({t, k}, 0.0f, c.mutable_starts());
  FillFloatTensor({k, g}, 0.1f, c.mutable_initial_hidden());
  FillFloatTensor({t, k, 2}, -0.3f, c.mutable_actions());
  FillFloatTensor({t, k}, -1.2f, c.mutable_log_probs());
  FillFloatTensor({t, k}, 0.7f, c.mutable_values());
  FillFloatTensor({t, k}, 0.01f, c.mutable_rewards());
  FillFloatTensor({t, k}, 0.0f, c.mutable_dones());
  FillFloatTensor({k}, 0.2f, c.mutable_bootstrap_value());
  FillFloatTensor({k, d}, 0.5f, c.mutable_bootstrap_observation());
  c.mutable_reward_terms()->set_goal(10);
  c.mutable_reward_terms()->set_pot(0.3);
  auto* e = c.add_episodes();
  e->set_kind(crowdrl::v1::EpisodeOutcome::KIND_REACH_GOAL);
  e->set_seed(7);
  e->set_steps(3);
  e->set_episode_return(9.5);
  e->set_navigation_time_s(0.75);
  e->set_path_length_m(1.2);
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 && argc != 4) {
    std::fprintf(stderr, "usage: %s DIR [D G]\n", argv[0]);
    return 2;
  }
  if (argc == 4) {
    d = std::atoll(argv[2]);
    g = std::atoll(argv[3]);
    if (d < 2 || g < 1) {
      std::fprintf(stderr, "D must be at least 2 and G at least 1\n");
      return 2;
    }
  }
  const std::string dir = argv[1];
  std::vector<std::pair<std::string, TrajectoryChunk>> seeds;
  seeds.emplace_back("good", Good(0));
  {
    TrajectoryChunk c = Good(1);
    std::vector<float> r = crowdrl::DecodeFloats(c.rewards());
    r[1] = std::nanf("");
    crowdrl::EncodeFloatTensor(r.data(), {4, 2}, c.mutable_rewards());
    seeds.emplace_back("nan_reward", c);
  }
  {
    TrajectoryChunk c = Good(2);
    c.mutable_observations()->set_shape(2, d - 1);
    seeds.emplace_back("wrong_shape", c);
  }
  {
    TrajectoryChunk c = Good(3);
    c.mutable_dones()->set_dtype(crowdrl::v1::Tensor::DTYPE_UINT8);
    seeds.emplace_back("wrong_dtype", c);
  }
  {
    TrajectoryChunk c = Good(4);
    c.mutable_values()->mutable_data()->resize(5);
    seeds.emplace_back("truncated", c);
  }
  {
    TrajectoryChunk c = Good(5);
    c.set_policy_version(99);
    seeds.emplace_back("future_version", c);
  }
  {
    TrajectoryChunk c = Good(6);
    c.mutable_episodes(0)->set_kind(crowdrl::v1::EpisodeOutcome::KIND_UNSPECIFIED);
    seeds.emplace_back("bad_episode", c);
  }
  // Wire enums outside the enum (proto3 keeps them) and extreme magnitudes.
  for (const int kind : {7, 100000, -1}) {
    TrajectoryChunk c = Good(7);
    c.mutable_episodes(0)->set_kind(static_cast<crowdrl::v1::EpisodeOutcome::Kind>(kind));
    seeds.emplace_back("kind_" + std::to_string(kind), c);
  }
  const auto spoil = [&](const std::string& name, float value,
                         crowdrl::v1::Tensor* (TrajectoryChunk::*field)()) {
    TrajectoryChunk c = Good(8);
    crowdrl::v1::Tensor* t = (c.*field)();
    std::vector<float> v = crowdrl::DecodeFloats(*t);
    v[0] = value;
    const std::vector<int64_t> shape(t->shape().begin(), t->shape().end());
    crowdrl::EncodeFloatTensor(v.data(), shape, t);
    seeds.emplace_back(name, c);
  };
  spoil("log_prob_minus_100", -100.0f, &TrajectoryChunk::mutable_log_probs);
  spoil("value_3e38", 3e38f, &TrajectoryChunk::mutable_values);
  spoil("observation_1e30", 1e30f, &TrajectoryChunk::mutable_observations);
  spoil("reward_1e9", 1e9f, &TrajectoryChunk::mutable_rewards);
  spoil("hidden_2", 2.0f, &TrajectoryChunk::mutable_initial_hidden);
  {
    TrajectoryChunk c = Good(9);
    c.mutable_episodes(0)->set_episode_return(1e300);
    seeds.emplace_back("episode_return_1e300", c);
  }
  {
    TrajectoryChunk c = Good(int64_t{1} << 62);
    seeds.emplace_back("sequence_2_62", c);
  }
  for (const auto& [name, chunk] : seeds) {
    std::ofstream out(dir + "/" + name, std::ios::binary);
    if (!chunk.SerializeToOstream(&out)) {
      std::fprintf(stderr, "cannot write %s/%s\n", dir.c_str(), name.c_str());
      return 1;
    }
  }
  std::printf("wrote %zu seeds to %s\n", seeds.size(), dir.c_str());
  return 0;
}
