// LearnerHub (leases, validation gate, queue, watchers) and the chunk
// validation, without gRPC or LibTorch.
#include "learner/hub.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "common/protocol.h"
#include "common/tensor_codec.h"
#include "config/config.h"
#include "env/crowd_env.h"
#include "gtest/gtest.h"
#include "learner/chunk_validation.h"
#include "tests/learner/hub_fixtures.h"
#include "tests/test_util.h"

namespace crowdrl::learner {
namespace {

class RecordingSink : public AckSink {
 public:
  void Send(const v1::ChunkAck& ack) override { acks.push_back(ack); }
  std::vector<v1::ChunkAck> acks;
};

TEST(HubTest, LeasesHaveDistinctSlotsAndSeedStreams) {
  std::vector<uint64_t> persisted;
  HubOptions o = Options();
  o.leases_issued = 5;
  o.persist_leases = [&](uint64_t n) {
    persisted.push_back(n);
    return absl::OkStatus();
  };
  LearnerHub hub(o);
  auto a = hub.Register(Request("a"));
  auto b = hub.Register(Request("b", 4));
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->actor_slot(), 0);
  EXPECT_EQ(b->actor_slot(), 1);
  EXPECT_EQ(a->seed_stream(), 5u);  // continues after the streams already used
  EXPECT_EQ(b->seed_stream(), 6u);
  EXPECT_NE(a->lease_id(), b->lease_id());
  EXPECT_EQ(a->num_envs(), 2);  // distributed.envs_per_actor
  EXPECT_EQ(b->num_envs(), 4);  // asked for
  EXPECT_EQ(a->policy_version(), 3);
  EXPECT_EQ(a->config().env().human_num(), 3);
  EXPECT_EQ(persisted, (std::vector<uint64_t>{6, 7}));

  // The slot of a closed stream is reused; its seed stream only when no
  // chunk of the lease was taken (nothing trained on those episodes).
  auto sink = std::make_shared<RecordingSink>();
  const uint64_t a_stream = hub.StreamOpened(a->lease_id());
  CROWDRL_EXPECT_OK(hub.Submit(Chunk(o, *a, 0, 3), 1, sink, a_stream));
  hub.StreamClosed(a_stream);
  hub.StreamClosed(hub.StreamOpened(b->lease_id()));
  auto c = hub.Register(Request("c"));
  auto d = hub.Register(Request("d"));
  ASSERT_TRUE(c.ok() && d.ok());
  EXPECT_EQ(c->actor_slot(), 0);
  EXPECT_EQ(c->seed_stream(), 6u);  // b's: b sent nothing
  EXPECT_EQ(d->actor_slot(), 1);
  EXPECT_EQ(d->seed_stream(), 7u);  // new; a's 5 was trained on
  EXPECT_EQ(persisted, (std::vector<uint64_t>{6, 7, 8}));
  EXPECT_EQ(hub.counters().seed_streams_reused, 1);
}

// 3,000 Registers that never stream (issue 14): at most kMaxWaitingLeases
// wait at a time, the rest evicted oldest first, and their seed streams come
// back, so the run's seed streams are not used up and a real actor still
// gets a fresh one. Live leases are capped as a whole.
TEST(HubTest, ARegisterFloodCannotUseUpSeedStreamsOrLeases) {
  HubOptions o = Options();
  LearnerHub hub(o);
  uint32_t highest_stream = 0;
  for (int i = 0; i < 3000; ++i) {
    auto lease = hub.Register(Request(absl::StrCat("flood-", i)));
    ASSERT_TRUE(lease.ok()) << i << ": " << lease.status();
    highest_stream = std::max(highest_stream, lease->seed_stream());
  }
  EXPECT_EQ(hub.counters().live_leases, static_cast<int>(kMaxWaitingLeases));
  EXPECT_EQ(hub.counters().leases_evicted, 3000 - static_cast<int64_t>(kMaxWaitingLeases));
  EXPECT_LT(highest_stream, kMaxWaitingLeases);
  auto real = hub.Register(Request("real"));
  ASSERT_TRUE(real.ok());
  EXPECT_LT(real->seed_stream(), kMaxWaitingLeases);
  const uint64_t real_stream = hub.StreamOpened(real->lease_id());
  CROWDRL_EXPECT_OK(hub.Submit(Chunk(o, *real, 0, 3), 1, std::make_shared<RecordingSink>(),
                               real_stream));

  // Leases held by streams count against kMaxLiveLeases.
  std::vector<uint64_t> streams;
  absl::Status refused;
  for (size_t i = 0; i < kMaxLiveLeases + 1; ++i) {
    auto lease = hub.Register(Request(absl::StrCat("held-", i)));
    if (!lease.ok()) {
      refused = lease.status();
      break;
    }
    streams.push_back(hub.StreamOpened(lease->lease_id()));
  }
  EXPECT_EQ(refused.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_TRUE(absl::StartsWith(refused.message(), "too_many_leases:")) << refused;
  EXPECT_EQ(hub.counters().live_leases, static_cast<int>(kMaxLiveLeases));
  EXPECT_EQ(hub.counters().registers_refused, 1);
  for (const uint64_t s : streams) hub.StreamClosed(s);
  // The real actor's lease survived all of it.
  EXPECT_EQ(hub.StreamingLeaseEnvs().count(real->lease_id()), 1u);
  hub.StreamClosed(real_stream);
}

TEST(HubTest, BadRegistrationsAreRefused) {
  LearnerHub hub(Options());
  EXPECT_EQ(hub.Register(Request("")).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(hub.Register(Request("x", 65)).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(hub.Register(Request("x", -1)).status().code(), absl::StatusCode::kInvalidArgument);
  HubOptions o = Options();
  o.persist_leases = [](uint64_t) { return absl::InternalError("disk full"); };
  LearnerHub failing(o);
  EXPECT_EQ(failing.Register(Request("x")).status().code(), absl::StatusCode::kUnavailable);
}

TEST(HubTest, SubmitQueuesValidChunksAndRejectsTheRest) {
  const HubOptions o = Options();
  LearnerHub hub(o);
  auto lease = hub.Register(Request("a"));
  ASSERT_TRUE(lease.ok());
  auto sink = std::make_shared<RecordingSink>();
  const uint64_t stream = hub.StreamOpened(0);  // bound by its first chunk
  CROWDRL_EXPECT_OK(hub.Submit(Chunk(o, *lease, 0, 3), 100, sink, stream));
  CROWDRL_EXPECT_OK(hub.Submit(Chunk(o, *lease, 1, 2), 100, sink, stream));  // older is fine here
  QueuedChunk q;
  ASSERT_TRUE(hub.Pop(&q, std::chrono::milliseconds(10)));
  EXPECT_EQ(q.chunk.sequence(), 0);
  EXPECT_EQ(q.actor_id, "a");
  EXPECT_EQ(q.sink, sink);

  auto code = [&](v1::TrajectoryChunk c) {
    return hub.Submit(std::move(c), 1, sink, stream).code();
  };
  EXPECT_EQ(code(Chunk(o, *lease, 2, 4)), absl::StatusCode::kInvalidArgument);   // future
  EXPECT_EQ(code(Chunk(o, *lease, 1, 3)), absl::StatusCode::kAlreadyExists);     // duplicate
  v1::TrajectoryChunk wrong_slot = Chunk(o, *lease, 2, 3);
  wrong_slot.set_actor_slot(7);
  EXPECT_EQ(code(wrong_slot), absl::StatusCode::kInvalidArgument);
  v1::TrajectoryChunk unknown = Chunk(o, *lease, 2, 3);
  unknown.set_lease_id(999);
  EXPECT_EQ(code(unknown), absl::StatusCode::kInvalidArgument);
  v1::TrajectoryChunk bad = Chunk(o, *lease, 2, 3);
  bad.mutable_values()->mutable_data()->resize(4);
  EXPECT_EQ(code(bad), absl::StatusCode::kInvalidArgument);

  // Capacity 3: one queued, two more fit, the fourth does not.
  CROWDRL_EXPECT_OK(hub.Submit(Chunk(o, *lease, 2, 3), 1, sink, stream));
  CROWDRL_EXPECT_OK(hub.Submit(Chunk(o, *lease, 3, 3), 1, sink, stream));
  EXPECT_EQ(code(Chunk(o, *lease, 4, 3)), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(hub.queue_depth(), 3u);

  const HubCounters c = hub.counters();
  EXPECT_EQ(c.chunks_received, 10);
  EXPECT_EQ(c.chunks_rejected, 6);
  EXPECT_EQ(c.rejected_by_reason.at("future_version"), 1);
  EXPECT_EQ(c.rejected_by_reason.at("duplicate_sequence"), 1);
  EXPECT_EQ(c.rejected_by_reason.at("slot_mismatch"), 1);
  EXPECT_EQ(c.rejected_by_reason.at("unknown_lease"), 1);
  EXPECT_EQ(c.rejected_by_reason.at("invalid_tensor"), 1);
  EXPECT_EQ(c.rejected_by_reason.at("queue_full"), 1);

  // A re-registration revokes the previous lease of the same actor.
  auto again = hub.Register(Request("a"));
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(code(Chunk(o, *lease, 9, 3)), absl::StatusCode::kInvalidArgument);
  hub.FinishTraining();
  EXPECT_EQ(code(Chunk(o, *again, 10, 3)), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(hub.Register(Request("b")).status().code(), absl::StatusCode::kFailedPrecondition);
}

// A lease is bound to the first stream that names it or sends on it; no other
// stream can send on it or release it (this revoked and locked out actors).
TEST(HubTest, LeasesAreBoundToOneStreamAndSequencesCannotJump) {
  const HubOptions o = Options();
  LearnerHub hub(o);
  auto victim = hub.Register(Request("victim"));
  auto other = hub.Register(Request("other"));
  ASSERT_TRUE(victim.ok() && other.ok());
  // Random 64-bit ids, not a counter.
  EXPECT_NE(victim->lease_id(), 0u);
  EXPECT_GT(std::max(victim->lease_id(), other->lease_id()), uint64_t{1} << 20);
  auto sink = std::make_shared<RecordingSink>();
  const uint64_t mine = hub.StreamOpened(victim->lease_id());
  EXPECT_EQ(hub.counters().bound_streams, 1);
  CROWDRL_EXPECT_OK(hub.Submit(Chunk(o, *victim, 0, 3), 1, sink, mine));

  // A stranger's stream names the victim's lease: it neither holds it nor
  // releases it when it closes.
  const uint64_t stranger = hub.StreamOpened(victim->lease_id());
  const absl::Status hijack = hub.Submit(Chunk(o, *victim, 1, 3), 1, sink, stranger);
  EXPECT_EQ(hijack.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ReasonOf(hijack), "wrong_stream");
  hub.StreamClosed(stranger);
  EXPECT_EQ(hub.counters().live_leases, 2);
  EXPECT_EQ(hub.counters().bound_streams, 1);  // open streams: 1 of 2 was an actor's
  CROWDRL_EXPECT_OK(hub.Submit(Chunk(o, *victim, 1, 3), 1, sink, mine));
  // One stream holds one lease: the victim's stream cannot send for another.
  EXPECT_EQ(ReasonOf(hub.Submit(Chunk(o, *other, 0, 3), 1, sink, mine)),
            "wrong_stream");

  // A sequence far ahead is refused and does not lock the next real chunk out.
  const absl::Status jump = hub.Submit(Chunk(o, *victim, int64_t{1} << 62, 3), 1, sink, mine);
  EXPECT_EQ(ReasonOf(jump), "sequence_jump");
  CROWDRL_EXPECT_OK(hub.Submit(Chunk(o, *victim, 2 + kSequenceJumpMargin, 3), 1, sink, mine));

  const uint64_t others = hub.StreamOpened(other->lease_id());
  EXPECT_EQ(ReasonOf(hub.Submit(Chunk(o, *other, -5, 3), 1, sink, others)),
            "sequence_jump");

  // The holder's stream closing releases the lease.
  hub.StreamClosed(mine);
  EXPECT_EQ(hub.counters().live_leases, 1);
  EXPECT_EQ(hub.counters().bound_streams, 1);  // the other's
  EXPECT_EQ(ReasonOf(hub.Submit(Chunk(o, *victim, 900, 3), 1, sink, mine)),
            "unknown_lease");
}

// A lease no stream takes expires; one held by a stream never does.
TEST(HubTest, LeasesWithoutAStreamExpire) {
  LearnerHub hub(Options());
  auto quiet = hub.Register(Request("registers-and-goes-quiet"));
  auto active = hub.Register(Request("active"));
  ASSERT_TRUE(quiet.ok() && active.ok());
  const uint64_t stream = hub.StreamOpened(active->lease_id());
  EXPECT_EQ(hub.ExpireUnstreamedLeases(std::chrono::hours(1)), 0);  // too young
  EXPECT_EQ(hub.ExpireUnstreamedLeases(std::chrono::seconds(0)), 1);
  EXPECT_EQ(hub.counters().live_leases, 1);
  EXPECT_EQ(hub.counters().leases_expired, 1);
  EXPECT_EQ(hub.StreamingLeaseEnvs().count(active->lease_id()), 1u);
  // Its slot is free again.
  auto next = hub.Register(Request("next"));
  ASSERT_TRUE(next.ok());
  EXPECT_EQ(next->actor_slot(), quiet->actor_slot());
  hub.StreamClosed(stream);
}

TEST(HubTest, SizeLimitsAreEnforcedAtRegistrationAndSubmission) {
  HubOptions o = Options();
  LearnerHub hub(o);
  auto lease = hub.Register(Request("a"));
  ASSERT_TRUE(lease.ok());
  const ChunkSpec spec{o.config.ppo().num_steps(), lease->num_envs(), o.obs_dim, o.gru_hidden};
  // A real chunk (no episodes) fits its bound, with room for outcomes only.
  const v1::TrajectoryChunk chunk = Chunk(o, *lease, 0, 3);
  const int64_t real = static_cast<int64_t>(chunk.ByteSizeLong());
  EXPECT_LT(real, MaxChunkBytes(spec));
  EXPECT_LT(MaxChunkBytes(spec) - real, 4096 + spec.steps * spec.envs * 80 + 1);
  auto sink = std::make_shared<RecordingSink>();
  const uint64_t stream = hub.StreamOpened(lease->lease_id());
  const absl::Status big = hub.Submit(chunk, MaxChunkBytes(spec) + 1, sink, stream);
  EXPECT_EQ(big.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(ReasonOf(big), "too_large");
  CROWDRL_EXPECT_OK(hub.Submit(chunk, real, sink, stream));
  EXPECT_EQ(hub.counters().rejected_by_reason.at("too_large"), 1);

  // An actor asking for more envs than one message can carry is refused.
  o.config.mutable_distributed()->set_max_message_bytes(MaxChunkBytes(spec));
  LearnerHub tight(o);
  CROWDRL_EXPECT_OK(tight.Register(Request("fits", lease->num_envs())).status());
  const absl::Status refused = tight.Register(Request("too_many", lease->num_envs() + 1)).status();
  EXPECT_EQ(refused.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(refused.message().find("distributed.max_message_bytes"), std::string::npos)
      << refused;
}

TEST(HubTest, UnauthenticatedCallsAreCountedByReason) {
  LearnerHub hub(Options());
  hub.CountUnauthenticated("bad_token");
  hub.CountUnauthenticated("bad_token");
  hub.CountUnauthenticated("missing_token");
  const HubCounters c = hub.counters();
  EXPECT_EQ(c.unauthenticated_by_reason.at("bad_token"), 2);
  EXPECT_EQ(c.unauthenticated_by_reason.at("missing_token"), 1);
  EXPECT_EQ(c.chunks_rejected, 0);
}

class RecordingWatcher : public WeightsWatcher {
 public:
  void Offer(std::shared_ptr<const PublishedWeights> w) override { versions.push_back(w->version); }
  void OfferDone() override { done = true; }
  std::vector<int64_t> versions;
  bool done = false;
};

TEST(HubTest, WatchersGetTheCurrentVersionAtOnceThenEveryNewOne) {
  LearnerHub hub(Options());
  hub.Publish(3, "w3");
  RecordingWatcher w;
  hub.AddWatcher(&w);
  EXPECT_EQ(w.versions, (std::vector<int64_t>{3}));
  hub.Publish(4, "w4");
  EXPECT_EQ(w.versions, (std::vector<int64_t>{3, 4}));
  EXPECT_EQ(hub.version(), 4);
  hub.FinishTraining();
  EXPECT_TRUE(w.done);
  hub.RemoveWatcher(&w);
  hub.Publish(5, "w5");
  EXPECT_EQ(w.versions.size(), 2u);
}

// Submitters, the loop, a publisher, watchers coming and going and a reader
// of the counters, all at once (the ThreadSanitizer build runs this: the hub
// is what the gRPC threads and the learner loop share).
TEST(HubTest, ConcurrentSubmitPopPublishAndWatch) {
  constexpr int kActors = 4;
  constexpr int kChunks = 40;
  const HubOptions o = Options();  // queue of 3: submitters must retry
  LearnerHub hub(o);
  std::vector<v1::Lease> leases;
  for (int a = 0; a < kActors; ++a) {
    auto lease = hub.Register(Request("actor-" + std::to_string(a)));
    ASSERT_TRUE(lease.ok());
    leases.push_back(*lease);
  }
  struct CountingSink : AckSink {
    void Send(const v1::ChunkAck&) override { acks.fetch_add(1); }
    std::atomic<int> acks{0};
  };
  auto sink = std::make_shared<CountingSink>();
  struct CountingWatcher : WeightsWatcher {
    void Offer(std::shared_ptr<const PublishedWeights> w) override {
      std::lock_guard<std::mutex> lock(mu);
      if (w->version > last) last = w->version;
    }
    void OfferDone() override { done = true; }
    std::mutex mu;
    int64_t last = -1;
    std::atomic<bool> done{false};
  };
  std::atomic<bool> submitting{true};
  std::vector<std::thread> threads;
  for (int a = 0; a < kActors; ++a) {
    threads.emplace_back([&, a] {
      const uint64_t stream = hub.StreamOpened(leases[a].lease_id());
      for (int i = 0; i < kChunks; ++i) {
        const v1::TrajectoryChunk chunk = Chunk(o, leases[a], i, o.initial_version);
        while (hub.Submit(chunk, 1, sink, stream).code() == absl::StatusCode::kResourceExhausted) {
          std::this_thread::yield();
        }
      }
    });
  }
  std::vector<std::vector<int64_t>> sequences(kActors);
  std::thread loop([&] {
    int popped = 0;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (popped < kActors * kChunks && std::chrono::steady_clock::now() < deadline) {
      QueuedChunk q;
      if (!hub.Pop(&q, std::chrono::milliseconds(10))) continue;
      ++popped;
      sequences[q.chunk.actor_slot()].push_back(q.chunk.sequence());
      v1::ChunkAck ack;
      ack.set_sequence(q.chunk.sequence());
      q.sink->Send(ack);
    }
  });
  std::thread publisher([&] {
    for (int64_t v = o.initial_version + 1; submitting; ++v) {
      hub.Publish(v, "weights");
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  std::thread watchers([&] {
    while (submitting) {
      CountingWatcher w;
      hub.AddWatcher(&w);
      std::this_thread::yield();
      hub.RemoveWatcher(&w);
    }
  });
  std::thread reader([&] {
    while (submitting) {
      (void)hub.counters();
      (void)hub.queue_depth();
      (void)hub.StreamingLeaseEnvs();
      (void)hub.version();
    }
  });
  for (int a = 0; a < kActors; ++a) threads[a].join();
  loop.join();
  submitting = false;
  publisher.join();
  watchers.join();
  reader.join();

  EXPECT_EQ(sink->acks.load(), kActors * kChunks);
  for (int a = 0; a < kActors; ++a) {
    const int slot = leases[a].actor_slot();
    ASSERT_EQ(sequences[slot].size(), static_cast<size_t>(kChunks)) << a;
    for (int i = 0; i < kChunks; ++i) EXPECT_EQ(sequences[slot][i], i) << a;
  }
  const HubCounters c = hub.counters();
  EXPECT_EQ(c.chunks_received - c.chunks_rejected, kActors * kChunks);
  EXPECT_EQ(c.chunks_rejected, c.rejected_by_reason.count("queue_full") != 0
                                   ? c.rejected_by_reason.at("queue_full")
                                   : 0);
  CountingWatcher late;
  hub.AddWatcher(&late);
  EXPECT_GT(late.last, o.initial_version);  // the newest version at once
  hub.FinishTraining();
  EXPECT_TRUE(late.done);
  hub.RemoveWatcher(&late);
}

TEST(ChunkValidationTest, NamesTheBrokenField) {
  const HubOptions o = Options();
  v1::Lease lease;
  lease.set_num_envs(2);
  const ChunkSpec spec{4, 2, o.obs_dim, o.gru_hidden};
  CROWDRL_EXPECT_OK(ValidateChunkTensors(Chunk(o, lease, 0, 0), spec));
  auto message = [&](const v1::TrajectoryChunk& c) {
    return std::string(ValidateChunkTensors(c, spec).message());
  };
  v1::TrajectoryChunk c = Chunk(o, lease, 0, 0);
  c.mutable_actions()->set_dtype(v1::Tensor::DTYPE_INT64);
  EXPECT_EQ(message(c), "actions: dtype DTYPE_INT64, expected DTYPE_FLOAT32");
  c = Chunk(o, lease, 0, 0);
  c.mutable_rewards()->set_shape(0, 5);
  EXPECT_EQ(message(c), "rewards: shape [5, 2], expected [4, 2]");
  c = Chunk(o, lease, 0, 0);
  c.mutable_initial_hidden()->mutable_data()->pop_back();
  EXPECT_EQ(message(c), "initial_hidden: 39 bytes, expected 40 for shape [2, 5]");
  c = Chunk(o, lease, 0, 0);
  std::vector<float> v = DecodeFloats(c.values());
  v[5] = INFINITY;
  EncodeFloatTensor(v.data(), {4, 2}, c.mutable_values());
  EXPECT_EQ(message(c), "values: element 5 is not finite (inf)");
  c = Chunk(o, lease, 0, 0);
  std::vector<float> d = DecodeFloats(c.dones());
  d[0] = 0.5f;
  EncodeFloatTensor(d.data(), {4, 2}, c.mutable_dones());
  EXPECT_EQ(message(c), "dones: element 0 is 0.5, expected 0 or 1");
  c = Chunk(o, lease, 0, 0);
  c.add_episodes()->set_steps(3);  // kind unset
  EXPECT_EQ(message(c), "episodes[0]: kind 0 is not a known outcome");
  c = Chunk(o, lease, 0, 0);
  c.mutable_reward_terms()->set_pot(NAN);
  EXPECT_EQ(message(c), "reward_terms: a sum is nan, not finite or beyond +-80000");
}

// proto3 keeps enum values it does not know; each must be refused before it
// is used as an index (kind 7 wrote past a 4-int array, 100000 crashed).
TEST(ChunkValidationTest, RefusesOutcomeKindsOutsideTheEnum) {
  const HubOptions o = Options();
  v1::Lease lease;
  lease.set_num_envs(2);
  const ChunkSpec spec{4, 2, o.obs_dim, o.gru_hidden};
  for (const int kind : {4, 7, 100000, -1, 1 << 30}) {
    v1::TrajectoryChunk c = Chunk(o, lease, 0, 0);
    v1::EpisodeOutcome* e = c.add_episodes();
    e->set_kind(static_cast<v1::EpisodeOutcome::Kind>(kind));
    e->set_steps(3);
    EXPECT_EQ(ValidateChunkTensors(c, spec).message(),
              absl::StrCat("episodes[0]: kind ", kind, " is not a known outcome"));
  }
  for (const int kind : {1, 2, 3}) {
    v1::TrajectoryChunk c = Chunk(o, lease, 0, 0);
    v1::EpisodeOutcome* e = c.add_episodes();
    e->set_kind(static_cast<v1::EpisodeOutcome::Kind>(kind));
    e->set_steps(3);
    CROWDRL_EXPECT_OK(ValidateChunkTensors(c, spec));
  }
}

// Finite but absurd magnitudes (each poisoned the weights for good) are
// refused, naming the field; values at the bounds pass.
TEST(ChunkValidationTest, RefusesMagnitudesNoActorProduces) {
  const HubOptions o = Options();
  v1::Lease lease;
  lease.set_num_envs(2);
  const ChunkSpec spec{4, 2, o.obs_dim, o.gru_hidden};
  const ChunkBounds b;
  auto with = [&](v1::Tensor* (v1::TrajectoryChunk::*field)(), float value) {
    v1::TrajectoryChunk c = Chunk(o, lease, 0, 0);
    v1::Tensor* t = (c.*field)();
    std::vector<float> v = DecodeFloats(*t);
    v[1] = value;
    EncodeFloatTensor(v.data(), std::vector<int64_t>(t->shape().begin(), t->shape().end()), t);
    return std::string(ValidateChunkTensors(c, spec).message());
  };
  EXPECT_EQ(with(&v1::TrajectoryChunk::mutable_values, 3e38f),
            "values: element 1 is 3e+38, outside [-1e+06, 1e+06]");
  EXPECT_EQ(with(&v1::TrajectoryChunk::mutable_observations, 1e30f),
            "observations: element 1 is 1e+30, outside [-1e+06, 1e+06]");
  EXPECT_EQ(with(&v1::TrajectoryChunk::mutable_log_probs, -1e7f),
            "log_probs: element 1 is -1e+07, outside [-1e+06, 1e+06]");
  EXPECT_EQ(with(&v1::TrajectoryChunk::mutable_rewards, 2e4f),
            "rewards: element 1 is 20000, outside [-10000, 10000]");
  EXPECT_EQ(with(&v1::TrajectoryChunk::mutable_initial_hidden, 1.5f),
            "initial_hidden: element 1 is 1.5, outside [-1.001, 1.001]");
  EXPECT_EQ(with(&v1::TrajectoryChunk::mutable_actions, -5e3f),
            "actions: element 1 is -5000, outside [-1000, 1000]");
  EXPECT_EQ(with(&v1::TrajectoryChunk::mutable_bootstrap_value, 1e7f),
            "bootstrap_value: element 1 is 1e+07, outside [-1e+06, 1e+06]");
  EXPECT_EQ(with(&v1::TrajectoryChunk::mutable_values, b.value), "");
  EXPECT_EQ(with(&v1::TrajectoryChunk::mutable_rewards, -b.reward), "");
  EXPECT_EQ(with(&v1::TrajectoryChunk::mutable_log_probs, -100.0f), "");  // the loss copes

  // An episode's return is bounded by its steps (a huge one would hold the
  // best checkpoint for good), its steps and lengths too.
  v1::TrajectoryChunk c = Chunk(o, lease, 0, 0);
  v1::EpisodeOutcome* e = c.add_episodes();
  e->set_kind(v1::EpisodeOutcome::KIND_REACH_GOAL);
  e->set_steps(3);
  e->set_episode_return(3 * b.reward);
  CROWDRL_EXPECT_OK(ValidateChunkTensors(c, spec));
  e->set_episode_return(1e300);
  EXPECT_NE(ValidateChunkTensors(c, spec).message().find("episodes[0]: return"),
            std::string::npos);
  e->set_episode_return(1);
  e->set_path_length_m(-1);
  EXPECT_FALSE(ValidateChunkTensors(c, spec).ok());
  e->set_path_length_m(1);
  e->set_intrusion_steps(4);
  EXPECT_FALSE(ValidateChunkTensors(c, spec).ok());
  e->set_intrusion_steps(0);
  e->set_steps(b.episode_steps + 1);
  EXPECT_FALSE(ValidateChunkTensors(c, spec).ok());
}

}  // namespace
}  // namespace crowdrl::learner
