// The distributed actor-learner with real processes on loopback: crowdrl
// train (learner + supervised actors), crowdrl learner + crowdrl actor,
// and a hand-written gRPC client that sends stale and malformed chunks.
#include <grpcpp/grpcpp.h>
#include <signal.h>

#include <filesystem>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "common/protocol.h"
#include "common/tensor_codec.h"
#include "config/config.h"
#include "crowdrl/v1/learner.grpc.pb.h"
#include "env/crowd_env.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "gtest/gtest.h"
#include "tests/integration/hand_client.h"
#include "tests/integration/run_files.h"
#include "tests/test_util.h"

namespace crowdrl::testing {
namespace {

// Small and quick: 5 humans, 2 PPO epochs; 480 env steps per update.
const std::vector<std::string> kQuick = {"--set", "env.human_num=5", "--set", "ppo.epochs=2"};

std::vector<std::string> Args(std::vector<std::string> args,
                              const std::vector<std::string>& more = {}) {
  args.insert(args.end(), kQuick.begin(), kQuick.end());
  args.insert(args.end(), more.begin(), more.end());
  return args;
}


TEST(DistributedTest, SyncTrainWithTwoActorsAgreesOnCounters) {
  const std::string dir = MakeTempDir("sync_train");
  const CommandResult r = RunCrowdrl(
      Args({"train", "--actors=2", "--skip_eval", "--run_dir=" + dir},
           {"--set", "ppo.total_env_steps=2400"}),
      240);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(absl::StrContains(r.err, "env steps")) << r.err;  // the progress line

  const auto summary = ReadJson(dir + "/summary.json");
  EXPECT_EQ(Num(summary, "updates"), 5);
  EXPECT_EQ(Num(summary, "env_steps"), 2400);  // E x T = 16 x 30 per update
  EXPECT_EQ(Num(summary, "policy_version"), 5);
  const auto curves = ReadCurves(dir);
  ASSERT_EQ(curves.size(), 5u);
  for (size_t i = 0; i < curves.size(); ++i) {
    EXPECT_EQ(curves[i].at("update"), i + 1);
    EXPECT_EQ(curves[i].at("policy_version"), i + 1);
    EXPECT_EQ(curves[i].at("env_steps"), 480.0 * (i + 1));
    EXPECT_EQ(curves[i].at("chunks"), 2);  // one chunk of 8 envs from each actor
    EXPECT_EQ(curves[i].at("mean_policy_lag"), 0);
  }
  // Every env step the learner trained on was acknowledged to its actor.
  const auto actors = ActorSummaries(dir + "/actors");
  ASSERT_EQ(actors.size(), 2u);
  double accepted = 0;
  for (const auto& a : actors) {
    accepted += Num(a, "accepted_env_steps");
    EXPECT_TRUE(Field(a, "training_done").bool_value());
    EXPECT_GE(Num(a, "last_version"), 4);
    EXPECT_LE(Num(a, "last_version"), 5);
    EXPECT_EQ(Num(a, "reconnects"), 0);
    EXPECT_GE(Num(a, "env_steps"), Num(a, "accepted_env_steps"));
  }
  EXPECT_EQ(accepted, 2400);
  EXPECT_TRUE(std::filesystem::exists(dir + "/checkpoints/ckpt-000000005.pt"));
}

TEST(DistributedTest, AsyncDropsStaleChunkAndRejectsMalformedOnes) {
  const std::string dir = MakeTempDir("async_stale");
  auto learner = ChildProcess::Start(
      Args({"learner", "--listen=127.0.0.1:0", "--run_dir=" + dir},
           {"--set", "distributed.mode=async", "--set", "distributed.max_policy_lag=1", "--set",
            "ppo.total_env_steps=100000000"}),
      dir + "/learner.log");
  ASSERT_TRUE(WaitFor([&] { return std::filesystem::exists(dir + "/learner.address"); }, 60))
      << Tail(dir + "/learner.log");
  std::string address = ReadFileOrDie(dir + "/learner.address");
  address.erase(address.find_last_not_of("\n") + 1);
  auto actor = ChildProcess::Start({"actor", "--learner=" + address}, dir + "/actor.log");

  // The standard health service answers for the server and the Learner service.
  {
    auto health = grpc::health::v1::Health::NewStub(
        grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
    for (const std::string service : {"", "crowdrl.v1.Learner", "no.such.Service"}) {
      grpc::ClientContext context;
      context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
      grpc::health::v1::HealthCheckRequest request;
      request.set_service(service);
      grpc::health::v1::HealthCheckResponse response;
      const grpc::Status status = health->Check(&context, request, &response);
      if (service == "no.such.Service") {
        EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
      } else {
        ASSERT_TRUE(status.ok()) << service << ": " << status.error_message();
        EXPECT_EQ(response.status(), grpc::health::v1::HealthCheckResponse::SERVING) << service;
      }
    }
  }

  HandClient client(address);
  v1::Lease lease;
  ASSERT_TRUE(client.Register(&lease).ok());
  EXPECT_EQ(lease.config().distributed().mode(), v1::DistributedConfig::ASYNC);
  ASSERT_TRUE(client.WaitForVersion(3, 120)) << Tail(dir + "/learner.log");

  grpc::ClientContext context;
  context.AddMetadata(kLeaseMetadataKey, absl::StrCat(lease.lease_id()));
  auto stream = client.stub()->StreamTrajectories(&context);
  v1::ChunkAck ack;
  // Version 0 is more than max_policy_lag = 1 behind.
  ASSERT_TRUE(stream->Write(ZeroChunk(lease, 0, 0)));
  ASSERT_TRUE(stream->Read(&ack));
  EXPECT_EQ(ack.sequence(), 0);
  EXPECT_FALSE(ack.accepted());
  EXPECT_EQ(ack.reason(), "stale_version");
  EXPECT_EQ(ack.code(), static_cast<int>(grpc::StatusCode::FAILED_PRECONDITION));
  // A NaN reward, then a wrong shape: INVALID_ARGUMENT, the stream stays up.
  v1::TrajectoryChunk nan_chunk = ZeroChunk(lease, 1, lease.policy_version());
  std::vector<float> rewards = DecodeFloats(nan_chunk.rewards());
  rewards[3] = std::nanf("");
  EncodeFloatTensor(rewards.data(), {nan_chunk.rewards().shape(0), nan_chunk.rewards().shape(1)},
                    nan_chunk.mutable_rewards());
  ASSERT_TRUE(stream->Write(nan_chunk));
  ASSERT_TRUE(stream->Read(&ack));
  EXPECT_EQ(ack.sequence(), 1);
  EXPECT_EQ(ack.code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_EQ(ack.reason(), "invalid_tensor");
  v1::TrajectoryChunk short_chunk = ZeroChunk(lease, 2, lease.policy_version());
  short_chunk.mutable_observations()->mutable_data()->resize(12);
  ASSERT_TRUE(stream->Write(short_chunk));
  ASSERT_TRUE(stream->Read(&ack));
  EXPECT_EQ(ack.code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  // Still serving: a chunk of an unknown lease is refused too.
  v1::TrajectoryChunk unknown = ZeroChunk(lease, 3, 0);
  unknown.set_lease_id(987654);
  ASSERT_TRUE(stream->Write(unknown));
  ASSERT_TRUE(stream->Read(&ack));
  EXPECT_EQ(ack.reason(), "unknown_lease");
  stream->WritesDone();
  stream->Finish();

  // Training went on meanwhile; SIGTERM checkpoints and stops it cleanly.
  const auto before = ReadCurves(dir).size();
  EXPECT_TRUE(WaitFor([&] { return ReadCurves(dir).size() > before + 2; }, 60));
  learner->Signal(SIGTERM);
  ASSERT_EQ(learner->Wait(60), std::optional<int>(0)) << Tail(dir + "/learner.log");
  const auto summary = ReadJson(dir + "/summary.json");
  EXPECT_GE(Num(Field(summary, "dropped"), "stale_version"), 1);
  EXPECT_EQ(Num(Field(summary, "rejected"), "invalid_tensor"), 2);
  EXPECT_EQ(Num(Field(summary, "rejected"), "unknown_lease"), 1);
  EXPECT_FALSE(Field(summary, "last_checkpoint").string_value().empty());
  actor->Signal(SIGTERM);
  EXPECT_EQ(actor->Wait(30), std::optional<int>(0)) << Tail(dir + "/actor.log");
}

TEST(DistributedTest, KilledActorIsReplacedAndTrainingContinues) {
  const std::string dir = MakeTempDir("actor_kill");
  // 100 updates: enough left after the kill for the replacement to start
  // and train (with 30, oneDNN's faster updates let the surviving actor
  // finish the run alone before the replacement registered).
  auto train = ChildProcess::Start(
      Args({"train", "--actors=2", "--skip_eval", "--run_dir=" + dir},
           {"--set", "ppo.total_env_steps=48000"}),
      dir + "/train.log");
  // Kill actor 0 once it has registered and training is under way.
  auto registered = [&] {
    const std::string log = dir + "/logs/actor-0.log";
    return std::filesystem::exists(log) && absl::StrContains(ReadFileOrDie(log), "registered:");
  };
  ASSERT_TRUE(WaitFor([&] { return registered() && ReadCurves(dir).size() >= 3; }, 120))
      << Tail(dir + "/train.log");
  const int victim = std::stoi(ReadFileOrDie(dir + "/actors/actor-0.pid"));
  ASSERT_EQ(::kill(victim, SIGKILL), 0);
  ASSERT_EQ(train->Wait(240), std::optional<int>(0)) << Tail(dir + "/train.log");
  const std::string log = ReadFileOrDie(dir + "/train.log");
  EXPECT_TRUE(absl::StrContains(log, "actor 0 was killed by signal 9; starting a replacement"))
      << log;
  const auto summary = ReadJson(dir + "/summary.json");
  EXPECT_EQ(Num(summary, "updates"), 100);
  EXPECT_EQ(Num(summary, "env_steps"), 48000);
  // The replacement (start 1 of actor 0) registered, trained and finished.
  ASSERT_TRUE(std::filesystem::exists(dir + "/actors/actor-0-1.json"));
  const auto replacement = ReadJson(dir + "/actors/actor-0-1.json");
  EXPECT_GT(Num(replacement, "accepted_env_steps"), 0);
  EXPECT_TRUE(Field(replacement, "training_done").bool_value());
  EXPECT_GE(Num(summary, "leases_granted"), 3);
}

TEST(DistributedTest, LearnerKilledAndResumedActorsReconnect) {
  const std::string dir = MakeTempDir("learner_kill");
  const int port = FreeLoopbackPort();
  ASSERT_GT(port, 0);
  const std::string address = absl::StrCat("127.0.0.1:", port);
  const std::vector<std::string> learner_args =
      Args({"learner", "--listen=" + address, "--run_dir=" + dir},
           {"--set", "ppo.total_env_steps=9600", "--set", "checkpoint.every_updates=2", "--set",
            "distributed.envs_per_actor=8"});
  auto learner = ChildProcess::Start(learner_args, dir + "/learner.log");
  std::vector<std::unique_ptr<ChildProcess>> actors;
  for (int i = 0; i < 2; ++i) {
    actors.push_back(ChildProcess::Start(
        {"actor", "--learner=" + address, absl::StrCat("--out=", dir, "/actor-", i, ".json")},
        absl::StrCat(dir, "/actor-", i, ".log")));
  }
  ASSERT_TRUE(WaitFor(
      [&] { return std::filesystem::exists(dir + "/checkpoints/ckpt-000000004.pt"); }, 120))
      << Tail(dir + "/learner.log");
  learner->Signal(SIGKILL);
  ASSERT_EQ(learner->Wait(30), std::optional<int>(128 + SIGKILL));
  const size_t rows_at_kill = ReadCurves(dir).size();
  ASSERT_GE(rows_at_kill, 4u);

  std::vector<std::string> resume_args = learner_args;
  resume_args.push_back("--resume");
  auto resumed = ChildProcess::Start(resume_args, dir + "/learner.log");
  ASSERT_EQ(resumed->Wait(240), std::optional<int>(0)) << Tail(dir + "/learner.log");
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(actors[i]->Wait(60), std::optional<int>(0))
        << Tail(absl::StrCat(dir, "/actor-", i, ".log"));
  }
  const auto summary = ReadJson(dir + "/summary.json");
  EXPECT_TRUE(Field(summary, "resumed").bool_value());
  EXPECT_EQ(Num(summary, "updates"), 20);
  EXPECT_EQ(Num(summary, "env_steps"), 9600);
  // The version numbers continue above every version the first learner used.
  EXPECT_GT(Num(summary, "policy_version"), 20);
  // The curve has each update once: the rows after the checkpoint were redone.
  const auto curves = ReadCurves(dir);
  ASSERT_EQ(curves.size(), 20u);
  for (size_t i = 0; i < curves.size(); ++i) EXPECT_EQ(curves[i].at("update"), i + 1);
  for (int i = 0; i < 2; ++i) {
    const auto a = ReadJson(absl::StrCat(dir, "/actor-", i, ".json"));
    EXPECT_GE(Num(a, "reconnects"), 1);
    EXPECT_TRUE(Field(a, "training_done").bool_value());
  }
  EXPECT_TRUE(absl::StrContains(ReadFileOrDie(dir + "/actor-0.log"), "reconnecting in"));
}

}  // namespace
}  // namespace crowdrl::testing
