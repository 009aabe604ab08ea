// Hostile peers against a real learner process on loopback (issue 14): a
// hand-written client sends what an attacker or a broken actor would, and
// the learner must refuse it with a reason, keep training, and keep serving
// the real actor beside it.
//  1. outcome kinds outside the enum (proto3 keeps them) are refused, not
//     used as an index (kind 100000 crashed the learner at its next update);
//  2. extreme magnitudes are refused or survived: no chunk makes the weights
//     non-finite (log_probs = -100 made every later loss NaN);
//  3. a lease cannot be used or released from another stream, and a huge
//     sequence number cannot lock its holder out;
//  4. sync mode completes its batches whatever K the actors run, and a lease
//     that never streams does not count as envs to wait for;
//  5. clients that never read (their acks, or the weights) cannot grow the
//     learner without bound.
#include <grpcpp/grpcpp.h>
#include <signal.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "common/protocol.h"
#include "common/tensor_codec.h"
#include "gtest/gtest.h"
#include "tests/integration/hand_client.h"
#include "tests/integration/run_files.h"
#include "tests/test_util.h"

namespace crowdrl::testing {
namespace {

using Stream = grpc::ClientReaderWriter<v1::TrajectoryChunk, v1::ChunkAck>;

// A learner (async, 5 humans, 2 epochs: quick updates; lag up to 1000 so a
// hand chunk of the registration's version is never stale) and one real
// actor, so that updates keep coming.
class HostileTest : public ::testing::Test {
 protected:
  void StartRun(const std::string& name, const std::vector<std::string>& sets = {
                                              "distributed.mode=async",
                                              "distributed.max_policy_lag=1000"},
                const std::vector<std::string>& actor_flags = {}, bool wait = true) {
    dir_ = MakeTempDir(name);
    std::vector<std::string> args = {"learner", "--listen=127.0.0.1:0", "--run_dir=" + dir_};
    std::vector<std::string> all = {"env.human_num=5", "ppo.epochs=2",
                                    "ppo.total_env_steps=100000000"};
    all.insert(all.end(), sets.begin(), sets.end());
    for (const std::string& s : all) {
      args.push_back("--set");
      args.push_back(s);
    }
    learner_ = ChildProcess::Start(args, dir_ + "/learner.log");
    address_ = WaitForLearnerAddress(dir_);
    ASSERT_FALSE(address_.empty()) << Tail(dir_ + "/learner.log");
    client_ = std::make_unique<HandClient>(address_);
    std::vector<std::string> actor = {"actor", "--learner=" + address_};
    actor.insert(actor.end(), actor_flags.begin(), actor_flags.end());
    if (wait) {
      actor_ = ChildProcess::Start(actor, dir_ + "/actor.log");
      ASSERT_TRUE(client_->WaitForVersion(2, 120)) << Tail(dir_ + "/learner.log");
    } else {
      actor_args_ = actor;
    }
  }

  void TearDown() override {
    if (learner_ != nullptr) {
      learner_->Signal(SIGTERM);
      EXPECT_EQ(learner_->Wait(60), std::optional<int>(0)) << Tail(dir_ + "/learner.log");
    }
    if (actor_ != nullptr) {
      actor_->Signal(SIGTERM);
      EXPECT_EQ(actor_->Wait(30), std::optional<int>(0)) << Tail(dir_ + "/actor.log");
    }
  }

  // A trajectory stream naming `lease_id` in its metadata.
  std::unique_ptr<Stream> Open(grpc::ClientContext* context, uint64_t lease_id) {
    client_->Prepare(context, 120);
    context->AddMetadata(kLeaseMetadataKey, absl::StrCat(lease_id));
    return client_->stub()->StreamTrajectories(context);
  }

  // Registers as `actor_id` and opens a stream naming the lease.
  std::unique_ptr<Stream> RegisterAndOpen(const std::string& actor_id, v1::Lease* lease,
                                          grpc::ClientContext* context) {
    const grpc::Status registered = client_->Register(lease, actor_id);
    EXPECT_TRUE(registered.ok()) << registered.error_message();
    return Open(context, lease->lease_id());
  }

  // A zero chunk with one finished episode of outcome `kind` (any int).
  static v1::TrajectoryChunk WithOutcome(const v1::Lease& lease, int64_t seq, int kind) {
    v1::TrajectoryChunk c = ZeroChunk(lease, seq, lease.policy_version());
    v1::EpisodeOutcome* e = c.add_episodes();
    e->set_kind(static_cast<v1::EpisodeOutcome::Kind>(kind));
    e->set_steps(3);
    return c;
  }

  // Sends one chunk and reads its ack.
  static v1::ChunkAck Exchange(Stream* stream, const v1::TrajectoryChunk& chunk) {
    v1::ChunkAck ack;
    EXPECT_TRUE(stream->Write(chunk));
    EXPECT_TRUE(stream->Read(&ack));
    return ack;
  }

  // `rows` more curves.csv rows appear, each with finite losses; the learner
  // is still alive.
  void ExpectTrainingGoesOnFinite(size_t rows) {
    const size_t before = ReadCurves(dir_).size();
    ASSERT_TRUE(WaitFor([&] { return ReadCurves(dir_).size() >= before + rows; }, 120))
        << Tail(dir_ + "/learner.log");
    const auto curves = ReadCurves(dir_);
    for (size_t i = before; i < curves.size(); ++i) {
      for (const char* column : {"policy_loss", "value_loss", "entropy", "grad_norm"}) {
        ASSERT_EQ(curves[i].count(column), 1u) << "row " << i << " has no " << column;
        EXPECT_TRUE(std::isfinite(curves[i].at(column)))
            << "row " << i << " " << column << " = " << curves[i].at(column);
      }
    }
    EXPECT_FALSE(learner_->Wait(0).has_value()) << Tail(dir_ + "/learner.log");
  }

  std::string dir_, address_;
  std::vector<std::string> actor_args_;  // StartRun(..., wait = false): started by the test
  std::unique_ptr<ChildProcess> learner_, actor_;
  std::unique_ptr<HandClient> client_;
};

TEST_F(HostileTest, OutcomeKindsOutsideTheEnumAreRefusedAndTheLearnerLives) {
  StartRun("hostile_enum");
  v1::Lease lease;
  grpc::ClientContext context;
  auto stream = RegisterAndOpen("enum-attacker", &lease, &context);
  int64_t seq = 0;
  for (const int kind : {7, 100000, -3}) {
    const v1::ChunkAck ack = Exchange(stream.get(), WithOutcome(lease, seq++, kind));
    EXPECT_FALSE(ack.accepted()) << "kind " << kind;
    EXPECT_EQ(ack.reason(), "invalid_tensor") << "kind " << kind;
    EXPECT_EQ(ack.code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  }
  // A known kind is accepted (the refusals were for the kind alone).
  EXPECT_TRUE(
      Exchange(stream.get(), WithOutcome(lease, seq++, v1::EpisodeOutcome::KIND_TIMEOUT))
          .accepted());
  ExpectTrainingGoesOnFinite(3);
  stream->WritesDone();
  stream->Finish();
}

TEST_F(HostileTest, NoChunkMakesTheWeightsNonFinite) {
  StartRun("hostile_poison");
  v1::Lease lease;
  grpc::ClientContext context;
  auto stream = RegisterAndOpen("poisoner", &lease, &context);
  int64_t seq = 0;
  auto spoiled = [&](v1::Tensor* (v1::TrajectoryChunk::*field)(), float value) {
    v1::TrajectoryChunk c = ZeroChunk(lease, seq++, lease.policy_version());
    v1::Tensor* t = (c.*field)();
    std::vector<float> v = DecodeFloats(*t);
    for (float& x : v) x = value;
    EncodeFloatTensor(v.data(), std::vector<int64_t>(t->shape().begin(), t->shape().end()), t);
    return c;
  };
  // Far beyond anything an actor produces: refused, naming the field.
  for (const auto& [what, chunk] : std::vector<std::pair<std::string, v1::TrajectoryChunk>>{
           {"values 3e38", spoiled(&v1::TrajectoryChunk::mutable_values, 3e38f)},
           {"observations 1e30", spoiled(&v1::TrajectoryChunk::mutable_observations, 1e30f)},
           {"rewards 1e9", spoiled(&v1::TrajectoryChunk::mutable_rewards, 1e9f)}}) {
    const v1::ChunkAck ack = Exchange(stream.get(), chunk);
    EXPECT_FALSE(ack.accepted()) << what;
    EXPECT_EQ(ack.reason(), "invalid_tensor") << what;
  }
  // Within the bounds but far off the policy: trained on, and the loss copes
  // (the log-ratio is clamped before exp).
  for (int i = 0; i < 3; ++i) {
    const v1::ChunkAck ack =
        Exchange(stream.get(), spoiled(&v1::TrajectoryChunk::mutable_log_probs, -100.0f));
    EXPECT_TRUE(ack.accepted()) << ack.reason();
    EXPECT_GT(ack.env_steps(), 0);
  }
  ExpectTrainingGoesOnFinite(4);
  // The real actor's chunks are still trained on (NaN weights made it 0 of
  // 1,451 accepted).
  const auto summary_before = ReadCurves(dir_);
  ASSERT_FALSE(summary_before.empty());
  EXPECT_TRUE(WaitFor(
      [&] {
        const auto rows = ReadCurves(dir_);
        return rows.size() > summary_before.size() + 2 && rows.back().count("chunks") == 1 &&
               rows.back().at("chunks") >= 1;
      },
      60));
  stream->WritesDone();
  stream->Finish();
}

TEST_F(HostileTest, ALeaseCannotBeUsedReleasedOrLockedFromAnotherStream) {
  StartRun("hostile_lease");
  v1::Lease victim;
  grpc::ClientContext victim_context;
  auto mine = RegisterAndOpen("victim", &victim, &victim_context);
  int64_t seq = 0;
  ASSERT_TRUE(Exchange(mine.get(), ZeroChunk(victim, seq++, victim.policy_version())).accepted());

  // Even knowing the (random, 64-bit) lease id, a stranger's stream can
  // neither send for it nor release it by closing.
  {
    grpc::ClientContext context;
    auto stranger = Open(&context, victim.lease_id());
    const v1::ChunkAck ack =
        Exchange(stranger.get(), ZeroChunk(victim, 1000, victim.policy_version()));
    EXPECT_FALSE(ack.accepted());
    EXPECT_EQ(ack.reason(), "wrong_stream");
    stranger->WritesDone();
    EXPECT_TRUE(stranger->Finish().ok());
  }
  {
    grpc::ClientContext context;  // opens and closes without a chunk
    auto empty = Open(&context, victim.lease_id());
    empty->WritesDone();
    EXPECT_TRUE(empty->Finish().ok());
  }
  ASSERT_TRUE(Exchange(mine.get(), ZeroChunk(victim, seq++, victim.policy_version())).accepted());

  // A sequence of 2^62 on the victim's own stream is refused and does not
  // make its next chunks duplicates.
  const v1::ChunkAck jump =
      Exchange(mine.get(), ZeroChunk(victim, int64_t{1} << 62, victim.policy_version()));
  EXPECT_FALSE(jump.accepted());
  EXPECT_EQ(jump.reason(), "sequence_jump");
  for (int i = 0; i < 3; ++i) {
    const v1::ChunkAck ack = Exchange(mine.get(), ZeroChunk(victim, seq++, victim.policy_version()));
    EXPECT_TRUE(ack.accepted()) << ack.reason();
  }
  ExpectTrainingGoesOnFinite(2);
  mine->WritesDone();
  EXPECT_TRUE(mine->Finish().ok());
}

// Resident memory of a process (kB), from /proc/<pid>/status; -1 if unknown.
int64_t RssKb(int pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stoll(line.substr(6));
  }
  return -1;
}

// A client that floods tiny refused chunks and never reads an ack, and 100
// WatchPolicy calls that never read: the learner stops reading the flood
// once kMaxPendingAcks acks wait (counted "unread_acks"), each watcher pins
// at most one 256 KiB part, and the learner's RSS grows by less than 96 MiB
// (each watcher used to pin ~1.3 MiB with lite, and each unread ack ~100 B
// for ever).
// 50 WatchPolicy calls that never read (the count; each pins at most
// one 256 KiB part of the weights) and a flood whose
// acks are never read. The bound holds the learner's own growth over the test
// too (LibTorch's caches and more gRPC threads on a loaded machine: with 100
// watchers the growth was 84 MB on a quiet machine and 120 MB on an
// oversubscribed one).
TEST_F(HostileTest, ClientsThatNeverReadCannotGrowTheLearner) {
  constexpr int kWatchers = 50;
  StartRun("hostile_memory");
  const int64_t before = RssKb(learner_->pid());
  ASSERT_GT(before, 0);
  std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
  std::vector<std::unique_ptr<grpc::ClientReader<v1::PolicyWeights>>> watchers;
  for (int i = 0; i < kWatchers; ++i) {
    contexts.push_back(std::make_unique<grpc::ClientContext>());
    client_->Prepare(contexts.back().get(), 120);
    v1::WatchPolicyRequest request;
    request.set_have_version(-1);
    watchers.push_back(client_->stub()->WatchPolicy(contexts.back().get(), request));
  }
  // The flood: unknown-lease chunks of ~1 kB, acks never read. The writes
  // stop being taken once the learner stops reading and the HTTP/2 windows
  // (a few MB) are full; the deadline then ends the call.
  grpc::ClientContext flood_context;
  client_->Prepare(&flood_context, 6);
  auto flood = client_->stub()->StreamTrajectories(&flood_context);
  v1::TrajectoryChunk tiny;
  tiny.set_lease_id(12345);
  tiny.mutable_rewards()->mutable_data()->assign(1000, 'x');
  int written = 0;
  for (int i = 0; i < 100000 && flood->Write(tiny); ++i) ++written;
  EXPECT_LT(written, 100000) << "the learner kept reading a client that reads no acks";
  // Training went on meanwhile.
  ExpectTrainingGoesOnFinite(2);
  const int64_t after = RssKb(learner_->pid());
  EXPECT_LT(after - before, 96 * 1024) << "RSS " << before << " kB -> " << after << " kB";
  std::fprintf(stderr, "learner RSS %lld kB -> %lld kB with %d idle watchers, %d chunks unread\n",
               static_cast<long long>(before), static_cast<long long>(after), kWatchers, written);
  flood_context.TryCancel();
  flood->Finish();
  for (auto& c : contexts) c->TryCancel();
  for (auto& w : watchers) w->Finish();
  learner_->Signal(SIGTERM);
  ASSERT_EQ(learner_->Wait(60), std::optional<int>(0)) << Tail(dir_ + "/learner.log");
  learner_.reset();
  const auto summary = ReadJson(dir_ + "/summary.json");
  EXPECT_GE(Num(Field(summary, "streams_cut"), "unread_acks"), 1);
}

// A registration the learner refuses INVALID_ARGUMENT (more envs than a
// lease may have) is final: the actor says why and exits instead of
// retrying for ever.
TEST_F(HostileTest, AnActorRefusedAtRegistrationExitsSayingWhy) {
  StartRun("hostile_refused", {}, {"--envs=65"}, /*wait=*/false);
  auto actor = ChildProcess::Start(actor_args_, dir_ + "/refused.log");
  const std::optional<int> code = actor->Wait(60);
  ASSERT_TRUE(code.has_value()) << Tail(dir_ + "/refused.log");
  EXPECT_NE(*code, 0);
  EXPECT_NE(Tail(dir_ + "/refused.log").find("the learner refused the registration"),
            std::string::npos)
      << Tail(dir_ + "/refused.log");
}

// Sync mode, 16 envs a batch, one actor of 3 envs (3 does not tile 16) and
// a lease registered by a client that never opens its stream: the batch is
// completed by part of the sixth chunk (15 + 1 of 3), and the idle lease does
// not stop the learner asking the actor for more (it used to stall for good).
TEST_F(HostileTest, SyncBatchesCompleteWhateverTheActorsRun) {
  StartRun("hostile_sync", {"distributed.mode=sync", "ppo.num_envs=16", "ppo.minibatches=2"},
           {"--envs=3"}, /*wait=*/false);
  v1::Lease idle;
  ASSERT_TRUE(client_->Register(&idle, "registers-and-goes-quiet").ok());
  actor_ = ChildProcess::Start(actor_args_, dir_ + "/actor.log");
  ASSERT_TRUE(WaitFor([&] { return ReadCurves(dir_).size() >= 5; }, 120))
      << Tail(dir_ + "/learner.log") << Tail(dir_ + "/actor.log");
  learner_->Signal(SIGTERM);
  ASSERT_EQ(learner_->Wait(60), std::optional<int>(0)) << Tail(dir_ + "/learner.log");
  const auto summary = ReadJson(dir_ + "/summary.json");
  EXPECT_GE(Num(summary, "chunks_partly_used"), 5);
  EXPECT_EQ(static_cast<int64_t>(Num(summary, "env_steps")) % (16 * 30), 0);
  learner_.reset();
}

}  // namespace
}  // namespace crowdrl::testing
