// The learner loop's batch rules (learner/batch_assembler.h) without gRPC or
// a network: sync drops stale and surplus chunks, takes the first envs of one
// that overfills, asks for more when the streaming leases cannot fill the
// batch, and orders the batch by slot; async takes lags up to
// max_policy_lag.
#include "learner/batch_assembler.h"

#include <map>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "tests/learner/hub_fixtures.h"

namespace crowdrl::learner {
namespace {

v1::Lease LeaseOf(int slot, uint64_t id, int envs) {
  v1::Lease lease;
  lease.set_actor_slot(slot);
  lease.set_lease_id(id);
  lease.set_num_envs(envs);
  return lease;
}

v1::RunConfig ConfigFor(v1::DistributedConfig::Mode mode, int num_envs) {
  v1::RunConfig c = TestConfig();
  c.mutable_distributed()->set_mode(mode);
  c.mutable_distributed()->set_max_policy_lag(1);
  c.mutable_ppo()->set_num_envs(num_envs);
  return c;
}

TEST(BatchAssemblerTest, SyncDropsStaleAndSurplusAndCutsTheChunkThatOverfills) {
  HubOptions o = Options();
  std::map<uint64_t, int> streaming = {{11, 2}, {12, 3}};
  std::vector<uint64_t> scaled;
  BatchAssembler a(
      ConfigFor(v1::DistributedConfig::SYNC, 4),
      [&](policy::RolloutBatch* b, uint64_t lease) {
        EXPECT_EQ(b->envs(), lease == 12 ? 3 : 2);  // every env of the lease, before a cut
        scaled.push_back(lease);
      },
      [&] { return streaming; });
  const v1::Lease first = LeaseOf(1, 11, 2), second = LeaseOf(0, 12, 3);

  const auto stale = a.Add(Chunk(o, first, 0, 2), 3);
  EXPECT_FALSE(stale.used);
  EXPECT_EQ(stale.drop_reason, ChunkRefusal::kStaleVersion);

  const auto d1 = a.Add(Chunk(o, first, 1, 3), 3);
  EXPECT_TRUE(d1.used);
  EXPECT_EQ(d1.envs_taken, 2);
  EXPECT_FALSE(d1.send_more);  // lease 12's 3 envs are still to come
  EXPECT_FALSE(a.full());

  const auto d2 = a.Add(Chunk(o, second, 0, 3), 3);  // 2 + 3 > 4: its first 2 envs
  EXPECT_TRUE(d2.used);
  EXPECT_EQ(d2.envs_taken, 2);
  EXPECT_EQ(a.partial_chunks(), 1);
  EXPECT_TRUE(a.full());

  const auto surplus = a.Add(Chunk(o, first, 2, 3), 3);
  EXPECT_FALSE(surplus.used);
  EXPECT_EQ(surplus.drop_reason, ChunkRefusal::kSurplus);

  BatchAssembler::Batch batch = a.Take();
  EXPECT_EQ(batch.chunks, 2);
  EXPECT_EQ(batch.rollout.envs(), 4);
  EXPECT_EQ(batch.rollout.steps(), 4);
  EXPECT_EQ(batch.lags, (std::vector<int64_t>{0, 0}));
  EXPECT_EQ(scaled, (std::vector<uint64_t>{11, 12}));
  EXPECT_FALSE(a.full());
  EXPECT_EQ(a.pending_chunks(), 0u);
}

TEST(BatchAssemblerTest, SyncAsksForMoreWhenTheStreamingLeasesCannotFillTheBatch) {
  HubOptions o = Options();
  BatchAssembler a(ConfigFor(v1::DistributedConfig::SYNC, 6), nullptr, [] {
    return std::map<uint64_t, int>{{7, 2}};
  });
  const v1::Lease only = LeaseOf(0, 7, 2);
  EXPECT_TRUE(a.Add(Chunk(o, only, 0, 3), 3).send_more);
  EXPECT_TRUE(a.Add(Chunk(o, only, 1, 3), 3).send_more);
  const auto last = a.Add(Chunk(o, only, 2, 3), 3);
  EXPECT_TRUE(last.used);
  EXPECT_FALSE(last.send_more);  // full
  EXPECT_TRUE(a.full());
  EXPECT_EQ(a.Take().chunks, 3);
}

TEST(BatchAssemblerTest, SyncOrdersTheBatchBySlotAndAsyncTakesLagsUpToTheLimit) {
  HubOptions o = Options();
  BatchAssembler sync(ConfigFor(v1::DistributedConfig::SYNC, 4), nullptr, nullptr);
  v1::TrajectoryChunk late = Chunk(o, LeaseOf(0, 1, 2), 0, 3);
  v1::TrajectoryChunk early = Chunk(o, LeaseOf(1, 2, 2), 0, 3);
  // Tell the chunks apart by their observations.
  testing::FillFloatTensor({4, 2, o.obs_dim}, 0.25f, late.mutable_observations());
  ASSERT_TRUE(sync.Add(early, 3).used);
  ASSERT_TRUE(sync.Add(late, 3).used);
  const BatchAssembler::Batch ordered = sync.Take();
  EXPECT_FLOAT_EQ(ordered.rollout.obs[0][0][0].item<float>(), 0.25f);  // slot 0 first
  EXPECT_FLOAT_EQ(ordered.rollout.obs[0][2][0].item<float>(), 0.5f);

  BatchAssembler async(ConfigFor(v1::DistributedConfig::ASYNC, 4), nullptr, nullptr);
  const v1::Lease lease = LeaseOf(0, 1, 2);
  const auto too_old = async.Add(Chunk(o, lease, 0, 1), 3);  // lag 2 > max_policy_lag 1
  EXPECT_FALSE(too_old.used);
  EXPECT_EQ(too_old.drop_reason, ChunkRefusal::kStaleVersion);
  EXPECT_TRUE(async.Add(Chunk(o, lease, 1, 2), 3).used);  // lag 1
  EXPECT_TRUE(async.Add(Chunk(o, lease, 2, 3), 3).used);
  EXPECT_TRUE(async.full());
  const BatchAssembler::Batch b = async.Take();
  EXPECT_EQ(b.lags, (std::vector<int64_t>{1, 0}));
  EXPECT_DOUBLE_EQ(b.mean_lag, 0.5);
}

TEST(BatchAssemblerTest, EpisodesAreKeptAndCountedByKind) {
  HubOptions o = Options();
  BatchAssembler a(ConfigFor(v1::DistributedConfig::SYNC, 2), nullptr, nullptr);
  v1::TrajectoryChunk c = Chunk(o, LeaseOf(0, 1, 2), 0, 3);
  for (const auto kind : {v1::EpisodeOutcome::KIND_REACH_GOAL, v1::EpisodeOutcome::KIND_COLLISION,
                          v1::EpisodeOutcome::KIND_REACH_GOAL}) {
    v1::EpisodeOutcome* e = c.add_episodes();
    e->set_kind(kind);
    e->set_episode_return(2.5);
  }
  ASSERT_TRUE(a.Add(c, 3).used);
  const BatchAssembler::Batch b = a.Take();
  const OutcomeCounts counts = CountOutcomes(b.episodes);
  EXPECT_EQ(counts.reach_goal, 2);
  EXPECT_EQ(counts.collision, 1);
  EXPECT_EQ(counts.timeout, 0);
  EXPECT_DOUBLE_EQ(counts.returns, 7.5);
}

}  // namespace
}  // namespace crowdrl::learner
