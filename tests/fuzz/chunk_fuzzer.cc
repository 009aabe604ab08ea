// Untrusted bytes as a TrajectoryChunk, the way gRPC hands them to the
// learner: protobuf parsing, the size gate, tensor validation and the hub's
// full Submit path (lease, slot, version, sequence, queue) must never crash,
// hang or read out of bounds, and whatever they accept must decode.
#include <cstdint>
#include <memory>
#include <string>

#include "common/tensor_codec.h"
#include "crowdrl/v1/learner.pb.h"
#include "env/seeds.h"
#include "learner/chunk_validation.h"
#include "learner/hub.h"
#include "tests/fuzz/fuzz_target.h"

namespace {

using crowdrl::learner::ChunkSpec;
using crowdrl::learner::LearnerHub;

// The spec the seed corpus was made for (tests/fuzz/make_chunk_seeds.cc).
constexpr ChunkSpec kSpec{4, 2, 12, 3};

class NullSink : public crowdrl::learner::AckSink {
 public:
  void Send(const crowdrl::v1::ChunkAck&) override {}
};

// The hub, its one live lease and the stream holding it.
struct Fixture {
  LearnerHub* hub = nullptr;
  uint64_t lease_id = 0;
  uint64_t stream = 0;
};

const Fixture& Hub() {
  static const Fixture fixture = [] {
    crowdrl::learner::HubOptions o;
    o.config.mutable_ppo()->set_num_steps(static_cast<int32_t>(kSpec.steps));
    o.config.mutable_distributed()->set_envs_per_actor(static_cast<int32_t>(kSpec.envs));
    o.config.mutable_distributed()->set_queue_capacity(4);
    o.config.mutable_distributed()->set_max_message_bytes(1 << 20);
    o.config.mutable_distributed()->set_credits(2);
    o.obs_dim = kSpec.obs_dim;
    o.gru_hidden = kSpec.gru_hidden;
    o.max_envs_per_actor = crowdrl::env::kMaxEnvsPerActor;
    o.initial_version = 2;
    Fixture f;
    f.hub = new LearnerHub(o);
    crowdrl::v1::RegisterRequest request;
    request.set_actor_id("fuzz");
    f.lease_id = f.hub->Register(request)->lease_id();  // slot 0
    f.stream = f.hub->StreamOpened(f.lease_id);
    return f;
  }();
  return fixture;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  crowdrl::v1::TrajectoryChunk chunk;
  if (!chunk.ParseFromArray(data, static_cast<int>(size))) return 0;
  (void)crowdrl::learner::MaxChunkBytes(kSpec);
  if (crowdrl::learner::ValidateChunkTensors(chunk, kSpec).ok()) {
    // Accepted chunks must decode to exactly the expected element counts.
    const auto obs = crowdrl::DecodeFloats(chunk.observations());
    if (static_cast<int64_t>(obs.size()) != kSpec.steps * kSpec.envs * kSpec.obs_dim) {
      __builtin_trap();
    }
  }
  const Fixture& f = Hub();
  // The seeds say lease 1; lease ids are random, so that one stands for the
  // live lease and every other value for an unknown one.
  if (chunk.lease_id() == 1) chunk.set_lease_id(f.lease_id);
  auto sink = std::make_shared<NullSink>();
  (void)f.hub->Submit(chunk, static_cast<int64_t>(size), sink, f.stream);
  (void)f.hub->Drain();  // keep the queue from filling up
  return 0;
}
