// Untrusted bytes as a TrajectoryChunk all the way through the learner loop,
// in-process with a real (lite) network: the hub's Submit, then the batch
// assembler's sync and async rules and decoding, return scaling, the PPO
// update, and the episode bookkeeping (outcome counts, the best-checkpoint
// tracker). Whatever is accepted must train to finite weights and finite
// stats; nothing may crash, hang or read out of bounds (issue 14). The seeds
// are tests/fuzz/corpus/learner (make_chunk_seeds DIR 36 128).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include <torch/torch.h>

#include "config/config.h"
#include "config/env_params.h"
#include "crowdrl/v1/learner.pb.h"
#include "env/crowd_env.h"
#include "env/seeds.h"
#include "learner/batch_assembler.h"
#include "learner/best_tracker.h"
#include "learner/hub.h"
#include "learner/ppo.h"
#include "policy/policy.h"
#include "tests/fuzz/fuzz_target.h"

namespace {

using crowdrl::learner::BatchAssembler;
using crowdrl::learner::LearnerHub;

// T 4, K 2 (one chunk fills a batch), D of 2 humans with const_vel, lite's G.
constexpr int64_t kSteps = 4, kEnvs = 2, kObsDim = 36, kGru = 128;
constexpr int64_t kVersion = 2;

class NullSink : public crowdrl::learner::AckSink {
 public:
  void Send(const crowdrl::v1::ChunkAck&) override {}
};

[[noreturn]] void Fail(const char* what) {
  std::fprintf(stderr, "learner_fuzzer: %s\n", what);
  std::abort();
}

crowdrl::v1::RunConfig Config(const std::string& mode) {
  auto config = crowdrl::LoadRunConfig(
      "", {"policy.kind=lite", "env.human_num=2", "env.predictor=const_vel",
           "distributed.mode=" + mode, "ppo.num_envs=2", "ppo.num_steps=4", "ppo.epochs=1",
           "ppo.minibatches=1", "ppo.return_scaling=true", "distributed.envs_per_actor=2",
           "distributed.queue_capacity=4", "distributed.credits=2",
           "distributed.max_policy_lag=1"});
  if (!config.ok()) Fail(std::string(config.status().message()).c_str());
  return *config;
}

struct Fixture {
  std::unique_ptr<LearnerHub> hub;
  uint64_t lease_id = 0;
  uint64_t stream = 0;
  std::unique_ptr<crowdrl::learner::PpoLearner> ppo;
  std::unique_ptr<BatchAssembler> sync, async;
  std::unique_ptr<crowdrl::learner::BestTracker> best;
};

Fixture& Get() {
  static Fixture* fixture = [] {
    torch::set_num_threads(1);
    auto* f = new Fixture();
    const crowdrl::v1::RunConfig sync = Config("sync");
    crowdrl::learner::HubOptions o;
    o.config = sync;
    o.obs_dim = crowdrl::env::CrowdEnv::ObservationSize(crowdrl::ToEnvParams(sync.env()));
    auto net = crowdrl::policy::MakeNetwork(sync);
    if (!net.ok()) Fail("no network");
    o.gru_hidden = (*net)->dims().gru_hidden;
    o.max_envs_per_actor = crowdrl::env::kMaxEnvsPerActor;
    if (o.obs_dim != kObsDim || o.gru_hidden != kGru) {
      Fail("the config's D or G no longer match the seed corpus: regenerate it");
    }
    o.initial_version = kVersion;
    f->hub = std::make_unique<LearnerHub>(o);
    crowdrl::v1::RegisterRequest request;
    request.set_actor_id("fuzz");
    f->lease_id = f->hub->Register(request)->lease_id();  // slot 0
    f->stream = f->hub->StreamOpened(f->lease_id);
    f->ppo = std::make_unique<crowdrl::learner::PpoLearner>(*net, sync.ppo(), 1);
    auto scale = [f](crowdrl::policy::RolloutBatch* b, uint64_t lease) {
      f->ppo->ScaleRewards(b, lease);
    };
    auto streaming = [f] { return f->hub->StreamingLeaseEnvs(); };
    f->sync = std::make_unique<BatchAssembler>(sync, scale, streaming);
    f->async = std::make_unique<BatchAssembler>(Config("async"), scale, streaming);
    f->best = std::make_unique<crowdrl::learner::BestTracker>(5);
    return f;
  }();
  return *fixture;
}

// One update on the assembled batch and its bookkeeping, as Learner::Update.
void Train(Fixture& f, BatchAssembler& assembler) {
  BatchAssembler::Batch batch = assembler.Take();
  if (batch.rollout.envs() < kEnvs || batch.rollout.steps() != kSteps) {
    Fail("a full batch with fewer than ppo.num_envs envs or another T");
  }
  const crowdrl::learner::PpoStats stats = f.ppo->Update(batch.rollout);
  if (!stats.skipped && !(std::isfinite(stats.policy_loss) && std::isfinite(stats.value_loss))) {
    Fail("an update that was not skipped has non-finite losses");
  }
  for (const torch::Tensor& p : f.ppo->net()->parameters()) {
    if (!torch::isfinite(p).all().item<bool>()) Fail("non-finite weights after an update");
  }
  const crowdrl::learner::OutcomeCounts counts = crowdrl::learner::CountOutcomes(batch.episodes);
  if (counts.reach_goal + counts.collision + counts.timeout >
      static_cast<double>(batch.episodes.size())) {
    Fail("more outcomes than episodes");
  }
  if (!std::isfinite(counts.returns)) Fail("a non-finite summed return was accepted");
  for (const auto& e : batch.episodes) f.best->Add(e.episode_return());
  (void)f.best->TakeImprovement();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  crowdrl::v1::TrajectoryChunk chunk;
  if (!chunk.ParseFromArray(data, static_cast<int>(size))) return 0;
  Fixture& f = Get();
  // The seeds say lease 1; lease ids are random, so that one stands for the
  // live lease and every other value for an unknown one.
  if (chunk.lease_id() == 1) chunk.set_lease_id(f.lease_id);
  // Each input is the first chunk after the previous one, whatever its number.
  static int64_t last_sequence = -1;
  if (chunk.sequence() >= 0 && chunk.sequence() <= last_sequence + 2) {
    chunk.set_sequence(last_sequence + 1);
  }
  auto sink = std::make_shared<NullSink>();
  if (!f.hub->Submit(chunk, static_cast<int64_t>(size), sink, f.stream).ok()) return 0;
  crowdrl::learner::QueuedChunk queued;
  if (!f.hub->Pop(&queued, std::chrono::milliseconds(0))) Fail("accepted but not queued");
  last_sequence = queued.chunk.sequence();
  for (BatchAssembler* assembler : {f.sync.get(), f.async.get()}) {
    const BatchAssembler::Decision d = assembler->Add(queued.chunk, kVersion);
    if (d.used && (d.envs_taken < 1 || d.envs_taken > kEnvs)) Fail("envs taken out of range");
    if (assembler->full()) Train(f, *assembler);
  }
  return 0;
}
