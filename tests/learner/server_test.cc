// The Learner gRPC server and its hub in one process, under concurrency:
// several clients register, stream chunks and watch multi-part weights while
// a loop thread pops, acknowledges and publishes; one client cancels
// mid-stream. Every chunk is acknowledged once, in order; every watcher sees
// whole versions in increasing order and then training_done; leases and
// streams are released at the end. The TSan build runs this (see
// docs/reliability.md).
#include "learner/server.h"

#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/impl/codegen/proto_utils.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "common/protocol.h"
#include "crowdrl/v1/learner.grpc.pb.h"
#include "gtest/gtest.h"
#include "tests/learner/hub_fixtures.h"
#include "tests/test_util.h"

namespace crowdrl::learner {
namespace {

constexpr int kClients = 4;
constexpr int kChunksPerClient = 12;
constexpr int kPublishEvery = 4;  // chunks between versions
// Just over one part (kWeightsPartBytes = 1 MiB): every version goes in two.
constexpr size_t kWeightsBytes = (1 << 20) + 4096;

struct ClientResult {
  int accepted = 0;
  bool acks_in_order = true;
  std::vector<int64_t> versions;  // complete versions seen, in order
  bool parts_in_order = true;
  bool training_done = false;
  grpc::Status register_status, stream_status;
};

void RunClient(const std::string& address, const HubOptions& o, int index, ClientResult* out) {
  auto stub = v1::Learner::NewStub(grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
  v1::Lease lease;
  {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
    v1::RegisterRequest request;
    request.set_actor_id(absl::StrCat("client-", index));
    out->register_status = stub->Register(&context, request, &lease);
    if (!out->register_status.ok()) return;
  }
  grpc::ClientContext watch_context;
  watch_context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  std::thread watcher([&] {
    v1::WatchPolicyRequest request;
    request.set_have_version(-1);
    auto reader = stub->WatchPolicy(&watch_context, request);
    v1::PolicyWeights w;
    int expected_part = 0;
    while (reader->Read(&w)) {
      if (w.training_done()) {
        out->training_done = true;
        continue;
      }
      if (w.part() != expected_part) out->parts_in_order = false;
      expected_part = w.part() + 1;
      if (expected_part == w.num_parts()) {
        if (!out->versions.empty() && w.policy_version() <= out->versions.back()) {
          out->parts_in_order = false;
        }
        out->versions.push_back(w.policy_version());
        expected_part = 0;
      }
    }
    reader->Finish();
  });
  grpc::ClientContext stream_context;
  stream_context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  stream_context.AddMetadata(kLeaseMetadataKey, absl::StrCat(lease.lease_id()));
  auto stream = stub->StreamTrajectories(&stream_context);
  for (int i = 0; i < kChunksPerClient; ++i) {
    if (!stream->Write(Chunk(o, lease, i, o.initial_version))) break;
    v1::ChunkAck ack;
    if (!stream->Read(&ack)) break;
    if (ack.sequence() != i) out->acks_in_order = false;
    if (ack.accepted()) out->accepted += 1;
  }
  stream->WritesDone();
  out->stream_status = stream->Finish();
  watcher.join();
}

TEST(LearnerServerTest, ConcurrentClientsStreamWatchAndCancel) {
  HubOptions o = Options();
  o.config.mutable_distributed()->set_queue_capacity(64);
  LearnerHub hub(o);
  absl::StatusOr<std::unique_ptr<LearnerServer>> server =
      LearnerServer::Start("127.0.0.1:0", &hub, nullptr);
  ASSERT_TRUE(server.ok()) << server.status();
  const std::string address = absl::StrCat("127.0.0.1:", (*server)->port());

  // The learner loop: acknowledge every chunk, publish a new two-part
  // version every kPublishEvery chunks, until all are in.
  std::atomic<bool> stop{false};
  std::atomic<int> popped{0};
  std::thread loop([&] {
    int64_t version = o.initial_version;
    hub.Publish(version, std::string(kWeightsBytes, 'w'));
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (!stop && std::chrono::steady_clock::now() < deadline) {
      QueuedChunk q;
      if (!hub.Pop(&q, std::chrono::milliseconds(20))) continue;
      v1::ChunkAck ack;
      ack.set_sequence(q.chunk.sequence());
      ack.set_accepted(true);
      ack.set_credits(1);
      q.sink->Send(ack);
      if (q.actor_id == "canceller") continue;
      if (++popped % kPublishEvery == 0) hub.Publish(++version, std::string(kWeightsBytes, 'w'));
    }
  });

  // One client that gives up mid-stream.
  std::thread canceller([&] {
    auto stub =
        v1::Learner::NewStub(grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
    v1::Lease lease;
    grpc::ClientContext context;
    v1::RegisterRequest request;
    request.set_actor_id("canceller");
    if (!stub->Register(&context, request, &lease).ok()) return;
    grpc::ClientContext stream_context;
    stream_context.AddMetadata(kLeaseMetadataKey, absl::StrCat(lease.lease_id()));
    auto stream = stub->StreamTrajectories(&stream_context);
    stream->Write(Chunk(o, lease, 0, o.initial_version));
    stream_context.TryCancel();
    stream->Finish();
  });

  std::vector<ClientResult> results(kClients);
  std::vector<std::thread> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.emplace_back(RunClient, address, o, i, &results[i]);
  }
  canceller.join();
  // Chunk streams end first; then the run finishes and the watchers end.
  const bool all_in =
      crowdrl::testing::WaitFor([&] { return popped >= kClients * kChunksPerClient; }, 60);
  hub.FinishTraining();
  for (std::thread& t : clients) t.join();
  stop = true;
  loop.join();
  ASSERT_TRUE(all_in) << popped << " chunks popped";

  for (int i = 0; i < kClients; ++i) {
    const ClientResult& r = results[i];
    ASSERT_TRUE(r.register_status.ok()) << r.register_status.error_message();
    EXPECT_TRUE(r.stream_status.ok()) << i << ": " << r.stream_status.error_message();
    EXPECT_EQ(r.accepted, kChunksPerClient) << i;
    EXPECT_TRUE(r.acks_in_order) << i;
    EXPECT_TRUE(r.parts_in_order) << i;
    EXPECT_FALSE(r.versions.empty()) << i;
    EXPECT_TRUE(r.training_done) << i;
  }
  // Every stream and lease is released once the calls are done.
  EXPECT_TRUE(crowdrl::testing::WaitFor(
      [&] { return hub.counters().open_streams == 0 && hub.counters().live_leases == 0; }, 10))
      << hub.counters().open_streams << " streams, " << hub.counters().live_leases
      << " leases";
  const HubCounters c = hub.counters();
  EXPECT_GE(c.chunks_received, kClients * kChunksPerClient);
  EXPECT_EQ(c.chunks_rejected, 0);
  EXPECT_EQ(c.leases_granted, kClients + 1);
  (*server)->Shutdown(1.0);
}

// Bytes that are no TrajectoryChunk (issue 14 item 8) are refused with an ack
// saying "undecodable" and counted; the stream stays usable.
TEST(LearnerServerTest, UndecodableBytesAreRefusedCountedAndTheStreamGoesOn) {
  const HubOptions o = Options();
  LearnerHub hub(o);
  absl::StatusOr<std::unique_ptr<LearnerServer>> server =
      LearnerServer::Start("127.0.0.1:0", &hub, nullptr);
  ASSERT_TRUE(server.ok()) << server.status();
  auto channel = grpc::CreateChannel(absl::StrCat("127.0.0.1:", (*server)->port()),
                                     grpc::InsecureChannelCredentials());
  v1::Lease lease;
  {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
    v1::RegisterRequest request;
    request.set_actor_id("raw-client");
    ASSERT_TRUE(v1::Learner::NewStub(channel)->Register(&context, request, &lease).ok());
  }
  grpc::GenericStub stub(channel);
  grpc::CompletionQueue cq;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  context.AddMetadata(kLeaseMetadataKey, absl::StrCat(lease.lease_id()));
  auto tag = [](intptr_t i) { return reinterpret_cast<void*>(i); };
  auto completed = [&](void* want) {
    void* got = nullptr;
    bool ok = false;
    const auto r =
        cq.AsyncNext(&got, &ok, std::chrono::system_clock::now() + std::chrono::seconds(20));
    return r == grpc::CompletionQueue::GOT_EVENT && got == want && ok;
  };
  std::unique_ptr<grpc::GenericClientAsyncReaderWriter> call =
      stub.PrepareCall(&context, "/crowdrl.v1.Learner/StreamTrajectories", &cq);
  call->StartCall(tag(1));
  ASSERT_TRUE(completed(tag(1)));

  const char garbage[] = {'\xff', '\xff', '\xff', '\xff', '\x01'};
  grpc::Slice slice(garbage, sizeof garbage);
  grpc::ByteBuffer bytes(&slice, 1);
  call->Write(bytes, tag(2));
  ASSERT_TRUE(completed(tag(2)));
  grpc::ByteBuffer reply;
  call->Read(&reply, tag(3));
  ASSERT_TRUE(completed(tag(3)));
  v1::ChunkAck ack;
  ASSERT_TRUE(grpc::SerializationTraits<v1::ChunkAck>::Deserialize(&reply, &ack).ok());
  EXPECT_FALSE(ack.accepted());
  EXPECT_EQ(ack.reason(), "undecodable");
  EXPECT_EQ(ack.code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_EQ(ack.sequence(), -1);

  // A real chunk on the same stream still goes through.
  grpc::ByteBuffer chunk;
  bool own = false;
  ASSERT_TRUE(grpc::SerializationTraits<v1::TrajectoryChunk>::Serialize(
                  Chunk(o, lease, 0, o.initial_version), &chunk, &own)
                  .ok());
  call->Write(chunk, tag(4));
  ASSERT_TRUE(completed(tag(4)));
  QueuedChunk queued;
  EXPECT_TRUE(hub.Pop(&queued, std::chrono::seconds(20)));
  EXPECT_EQ(queued.chunk.sequence(), 0);

  const HubCounters c = hub.counters();
  EXPECT_EQ(c.chunks_received, 2);
  EXPECT_EQ(c.chunks_rejected, 1);
  EXPECT_EQ(c.rejected_by_reason.at("undecodable"), 1);
  call->WritesDone(tag(5));
  ASSERT_TRUE(completed(tag(5)));
  grpc::Status status;
  call->Finish(&status, tag(6));
  ASSERT_TRUE(completed(tag(6)));
  EXPECT_TRUE(status.ok()) << status.error_message();
  call.reset();
  cq.Shutdown();
  void* ignored_tag = nullptr;
  bool ignored_ok = false;
  while (cq.Next(&ignored_tag, &ignored_ok)) {
  }
  (*server)->Shutdown(1.0);
}

}  // namespace
}  // namespace crowdrl::learner
