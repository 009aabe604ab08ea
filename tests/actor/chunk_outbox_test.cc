// The outbox's rules (actor/chunk_outbox.h) without a network: what stays
// unacknowledged, what a new session re-sends and relabels, when a chunk
// becomes undeliverable, the credit window, and how each ack is counted.
#include "actor/chunk_outbox.h"

#include <atomic>
#include <thread>

#include "gtest/gtest.h"
#include "grpcpp/support/status_code_enum.h"

namespace crowdrl::actor {
namespace {

v1::TrajectoryChunk Chunk(int64_t sequence) {
  v1::TrajectoryChunk c;
  c.set_sequence(sequence);
  c.set_lease_id(1);
  c.set_actor_slot(0);
  return c;
}

v1::ChunkAck Ack(int64_t sequence, bool accepted, int credits = 1) {
  v1::ChunkAck a;
  a.set_sequence(sequence);
  a.set_accepted(accepted);
  a.set_credits(credits);
  a.set_env_steps(accepted ? 480 : 0);
  return a;
}

const auto kNever = [] { return false; };

TEST(ChunkOutboxTest, AcceptedChunksLeaveAndAreCounted) {
  ChunkOutbox box;
  box.BeginSession(1, 0, 2);
  box.Add(Chunk(0));
  box.Add(Chunk(1));
  EXPECT_EQ(box.unacked(), 2u);
  EXPECT_FALSE(box.progressed());
  EXPECT_EQ(box.OnAck(Ack(1, true)).kind, AckEffect::kAccepted);
  EXPECT_EQ(box.unacked(), 1u);
  EXPECT_TRUE(box.progressed());
  const OutboxCounts c = box.counts();
  EXPECT_EQ(c.chunks_sent, 2);
  EXPECT_EQ(c.chunks_accepted, 1);
  EXPECT_EQ(c.accepted_env_steps, 480);
  EXPECT_EQ(c.chunks_lost, 0);
}

TEST(ChunkOutboxTest, ANewSessionResendsWhatIsLeftRelabelledOldestFirst) {
  ChunkOutbox box;
  box.BeginSession(1, 0, 4);
  for (int s = 0; s < 3; ++s) box.Add(Chunk(s));
  box.OnAck(Ack(1, true));
  const Resend resend = box.BeginSession(/*lease_id=*/7, /*actor_slot=*/2, 4);
  ASSERT_EQ(resend.chunks.size(), 2u);
  EXPECT_EQ(resend.chunks[0].sequence(), 0);
  EXPECT_EQ(resend.chunks[1].sequence(), 2);
  for (const v1::TrajectoryChunk& c : resend.chunks) {
    EXPECT_EQ(c.lease_id(), 7);
    EXPECT_EQ(c.actor_slot(), 2);
  }
  EXPECT_EQ(resend.undeliverable, 0);
  EXPECT_EQ(box.counts().chunks_resent, 2);
  EXPECT_FALSE(box.progressed()) << "progress is per session";
}

TEST(ChunkOutboxTest, AChunkSentOneMoreThanMaxResendsTimesIsUndeliverable) {
  ChunkOutbox box(/*max_resends=*/2);
  box.BeginSession(1, 0, 1);
  box.Add(Chunk(0));  // send 1
  EXPECT_EQ(box.BeginSession(2, 0, 1).chunks.size(), 1u);  // send 2
  EXPECT_EQ(box.BeginSession(3, 0, 1).chunks.size(), 1u);  // send 3
  const Resend last = box.BeginSession(4, 0, 1);
  EXPECT_TRUE(last.chunks.empty());
  EXPECT_EQ(last.undeliverable, 1);
  EXPECT_EQ(box.unacked(), 0u);
  const OutboxCounts c = box.counts();
  EXPECT_EQ(c.chunks_resent, 2);
  EXPECT_EQ(c.chunks_lost, 1);
  EXPECT_EQ(c.lost_by_reason.at("undeliverable"), 1);
}

TEST(ChunkOutboxTest, RefusalsAreLostByReasonDuplicatesAreNot) {
  ChunkOutbox box;
  box.BeginSession(1, 0, 8);
  for (int s = 0; s < 4; ++s) box.Add(Chunk(s));
  v1::ChunkAck stale = Ack(0, false);
  stale.set_reason("stale_version");
  const AckEffect e = box.OnAck(stale);
  EXPECT_EQ(e.kind, AckEffect::kLost);
  EXPECT_EQ(e.lost_reason, "stale_version");
  v1::ChunkAck duplicate = Ack(1, false);
  duplicate.set_code(static_cast<int>(grpc::StatusCode::ALREADY_EXISTS));
  duplicate.set_reason("duplicate_sequence");
  EXPECT_EQ(box.OnAck(duplicate).kind, AckEffect::kDuplicate);
  EXPECT_EQ(box.OnAck(Ack(2, false)).lost_reason, "refused") << "no reason given";
  v1::ChunkAck odd = Ack(3, false);
  odd.set_reason(std::string(1000, 'x'));  // a learner's reason is not trusted as a label
  EXPECT_EQ(box.OnAck(odd).lost_reason, "other");
  const OutboxCounts c = box.counts();
  EXPECT_EQ(c.chunks_duplicate, 1);
  EXPECT_EQ(c.chunks_lost, 3);
  EXPECT_EQ(c.lost_by_reason.size(), 3u);
  EXPECT_EQ(box.unacked(), 0u) << "every acknowledged chunk leaves, whatever the ack says";
}

TEST(ChunkOutboxTest, AnAckForAnUnknownSequenceChangesOnlyTheWindow) {
  ChunkOutbox box;
  box.BeginSession(1, 0, 1);
  box.Add(Chunk(0));
  ASSERT_TRUE(box.AcquireCredit(absl::Seconds(1), kNever));
  box.OnAck(Ack(99, true, /*credits=*/3));
  EXPECT_EQ(box.unacked(), 1u);
  EXPECT_EQ(box.in_flight(), 1);
  EXPECT_EQ(box.credits(), 3);
  box.OnAck(Ack(98, true, /*credits=*/0));
  EXPECT_EQ(box.credits(), 1) << "the window never closes completely";
}

TEST(ChunkOutboxTest, CreditsBoundTheChunksInFlight) {
  ChunkOutbox box;
  box.BeginSession(1, 0, 2);
  box.Add(Chunk(0));
  box.Add(Chunk(1));
  box.Add(Chunk(2));
  EXPECT_TRUE(box.AcquireCredit(absl::Seconds(1), kNever));
  EXPECT_TRUE(box.AcquireCredit(absl::Seconds(1), kNever));
  EXPECT_FALSE(box.AcquireCredit(absl::Milliseconds(50), kNever)) << "window full";
  box.OnAck(Ack(0, true, 2));
  EXPECT_TRUE(box.AcquireCredit(absl::Milliseconds(50), kNever));
  EXPECT_EQ(box.in_flight(), 2);
}

TEST(ChunkOutboxTest, AWaitingSenderWakesOnAnAckFromAnotherThread) {
  ChunkOutbox box;
  box.BeginSession(1, 0, 1);
  box.Add(Chunk(0));
  ASSERT_TRUE(box.AcquireCredit(absl::Seconds(1), kNever));
  std::thread acker([&box] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    box.OnAck(Ack(0, true));
  });
  EXPECT_TRUE(box.AcquireCredit(absl::Seconds(10), kNever));
  acker.join();
}

TEST(ChunkOutboxTest, ABrokenStreamOrAStopEndsTheWait) {
  ChunkOutbox box;
  box.BeginSession(1, 0, 1);
  ASSERT_TRUE(box.AcquireCredit(absl::Seconds(1), kNever));
  std::atomic<bool> stop{false};
  std::thread stopper([&stop] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    stop = true;
  });
  EXPECT_FALSE(box.AcquireCredit(absl::Seconds(10), [&stop] { return stop.load(); }));
  stopper.join();
  box.MarkBroken();
  EXPECT_FALSE(box.AcquireCredit(absl::Seconds(10), kNever));
  box.WaitDrained(absl::Seconds(10));  // returns at once: broken
  box.BeginSession(2, 0, 1);
  EXPECT_TRUE(box.AcquireCredit(absl::Seconds(1), kNever)) << "a new session starts clean";
}

TEST(ChunkOutboxTest, SendMoreRemembersTheSequenceAndExitCountsTheRest) {
  ChunkOutbox box;
  box.BeginSession(1, 0, 1);
  EXPECT_EQ(box.more_wanted_sequence(), -1);
  box.Add(Chunk(5));
  box.Add(Chunk(6));
  v1::ChunkAck more = Ack(5, true);
  more.set_send_more(true);
  box.OnAck(more);
  EXPECT_EQ(box.more_wanted_sequence(), 5);
  EXPECT_EQ(box.AbandonAll("unacknowledged_at_exit"), 1);
  EXPECT_EQ(box.unacked(), 0u);
  EXPECT_EQ(box.counts().lost_by_reason.at("unacknowledged_at_exit"), 1);
}

}  // namespace
}  // namespace crowdrl::actor
