// Reliability with real processes on loopback: every class of bad chunk gets
// its own status, reason and counter while training goes on; a learner paused
// with SIGSTOP is waited out and rejoined; a corrupt newest checkpoint is set
// aside and the previous one resumed; an unwritable or full run directory
// stops the learner with an error naming the file, and the actors keep
// waiting for a learner instead of believing the run finished.
#include <grpcpp/grpcpp.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "common/protocol.h"
#include "common/tensor_codec.h"
#include "gtest/gtest.h"
#include "tests/integration/hand_client.h"
#include "tests/integration/run_files.h"
#include "tests/test_util.h"

namespace crowdrl::testing {
namespace {

namespace fs = std::filesystem;

// Small and quick: 5 humans, 2 PPO epochs; 480 env steps per update.
std::vector<std::string> Quick(std::vector<std::string> args,
                               const std::vector<std::string>& sets) {
  for (const std::string& s : {std::string("env.human_num=5"), std::string("ppo.epochs=2")}) {
    args.push_back("--set");
    args.push_back(s);
  }
  for (const std::string& s : sets) {
    args.push_back("--set");
    args.push_back(s);
  }
  return args;
}

// The value of `name{reason="<reason>"}` on a metrics page; -1 if absent.
double LabelledCounter(const std::string& page, const std::string& name,
                       const std::string& reason) {
  std::smatch m;
  const std::regex re(name + "\\{reason=\"" + reason + "\"\\} ([0-9.e+]+)");
  return std::regex_search(page, m, re) ? std::stod(m[1].str()) : -1;
}

// True once `pid` has exited (no such process, or a zombie nobody reaped yet).
bool ProcessGone(int pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return true;
  const size_t close = line.rfind(')');
  return close == std::string::npos || close + 2 >= line.size() || line[close + 2] == 'Z';
}

struct Refusal {
  std::string what;
  v1::TrajectoryChunk chunk;
  grpc::StatusCode code;
  std::string reason;
};

TEST(FaultsTest, EveryBadChunkHasItsStatusReasonAndCounterAndTrainingGoesOn) {
  const std::string dir = MakeTempDir("bad_chunks");
  auto learner = ChildProcess::Start(
      Quick({"learner", "--listen=127.0.0.1:0", "--run_dir=" + dir},
            {"distributed.mode=async", "distributed.max_policy_lag=1",
             "distributed.max_message_bytes=1048576", "ppo.total_env_steps=100000000"}),
      dir + "/learner.log");
  const std::string address = WaitForLearnerAddress(dir);
  ASSERT_FALSE(address.empty()) << Tail(dir + "/learner.log");
  auto actor = ChildProcess::Start({"actor", "--learner=" + address}, dir + "/actor.log");

  HandClient client(address);
  v1::Lease lease;
  ASSERT_TRUE(client.Register(&lease).ok());
  // Registration itself is checked: more envs than an actor may run.
  {
    grpc::ClientContext context;
    client.Prepare(&context);
    v1::RegisterRequest request;
    request.set_actor_id("greedy");
    request.set_num_envs(256);
    v1::Lease refused;
    const grpc::Status status = client.stub()->Register(&context, request, &refused);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_TRUE(absl::StrContains(status.error_message(), "num_envs")) << status.error_message();
  }
  ASSERT_TRUE(client.WaitForVersion(3, 120)) << Tail(dir + "/learner.log");
  const int64_t version = lease.policy_version();

  int64_t seq = 0;
  auto chunk = [&](int64_t v) { return ZeroChunk(lease, seq++, v); };
  std::vector<Refusal> cases;
  {
    v1::TrajectoryChunk c = chunk(version);
    c.mutable_rewards()->set_dtype(v1::Tensor::DTYPE_INT64);
    cases.push_back({"int64 rewards", c, grpc::StatusCode::INVALID_ARGUMENT, "invalid_tensor"});
  }
  {
    v1::TrajectoryChunk c = chunk(version);
    c.mutable_actions()->set_shape(2, 3);  // [T, K, 3]
    cases.push_back({"actions [T,K,3]", c, grpc::StatusCode::INVALID_ARGUMENT, "invalid_tensor"});
  }
  {
    v1::TrajectoryChunk c = chunk(version);
    std::vector<float> r = DecodeFloats(c.rewards());
    r[3] = std::nanf("");
    EncodeFloatTensor(r.data(), {c.rewards().shape(0), c.rewards().shape(1)},
                      c.mutable_rewards());
    cases.push_back({"NaN reward", c, grpc::StatusCode::INVALID_ARGUMENT, "invalid_tensor"});
  }
  {
    v1::TrajectoryChunk c = chunk(version);
    std::vector<float> v = DecodeFloats(c.values());
    v[0] = std::numeric_limits<float>::infinity();
    EncodeFloatTensor(v.data(), {c.values().shape(0), c.values().shape(1)}, c.mutable_values());
    cases.push_back({"Inf value", c, grpc::StatusCode::INVALID_ARGUMENT, "invalid_tensor"});
  }
  {
    v1::TrajectoryChunk c = chunk(version);
    c.mutable_observations()->mutable_data()->resize(12);
    cases.push_back({"truncated observations", c, grpc::StatusCode::INVALID_ARGUMENT,
                     "invalid_tensor"});
  }
  {
    v1::TrajectoryChunk c = chunk(version);
    c.mutable_observations()->mutable_data()->append(300000, '\0');
    cases.push_back({"oversized observations", c, grpc::StatusCode::RESOURCE_EXHAUSTED,
                     "too_large"});
  }
  {
    v1::TrajectoryChunk c = chunk(version);
    c.set_lease_id(987654);
    cases.push_back({"unknown lease", c, grpc::StatusCode::INVALID_ARGUMENT, "unknown_lease"});
  }
  {
    v1::TrajectoryChunk c = chunk(version);
    c.set_actor_slot(lease.actor_slot() + 7);
    cases.push_back({"wrong slot", c, grpc::StatusCode::INVALID_ARGUMENT, "slot_mismatch"});
  }
  cases.push_back({"future version", chunk(version + 1000), grpc::StatusCode::INVALID_ARGUMENT,
                   "future_version"});
  // Version 0 is more than max_policy_lag = 1 behind version >= 3.
  cases.push_back({"stale version", chunk(0), grpc::StatusCode::FAILED_PRECONDITION,
                   "stale_version"});
  // Reusing the sequence number of the stale chunk (it was queued).
  {
    v1::TrajectoryChunk c = chunk(0);
    c.set_sequence(seq - 2);
    cases.push_back({"duplicate sequence", c, grpc::StatusCode::ALREADY_EXISTS,
                     "duplicate_sequence"});
  }

  grpc::ClientContext context;
  client.Prepare(&context, 120);
  context.AddMetadata(kLeaseMetadataKey, absl::StrCat(lease.lease_id()));
  auto stream = client.stub()->StreamTrajectories(&context);
  for (const Refusal& r : cases) {
    ASSERT_TRUE(stream->Write(r.chunk)) << r.what;
    v1::ChunkAck ack;
    ASSERT_TRUE(stream->Read(&ack)) << r.what;
    EXPECT_EQ(ack.sequence(), r.chunk.sequence()) << r.what;
    EXPECT_FALSE(ack.accepted()) << r.what;
    EXPECT_EQ(ack.code(), static_cast<int>(r.code)) << r.what;
    EXPECT_EQ(ack.reason(), r.reason) << r.what;
  }
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());

  // Beyond the transport limit (1 MiB) gRPC itself ends the stream with
  // RESOURCE_EXHAUSTED; the learner goes on.
  {
    grpc::ClientContext big_context;
    client.Prepare(&big_context, 30);
    big_context.AddMetadata(kLeaseMetadataKey, absl::StrCat(lease.lease_id()));
    auto big_stream = client.stub()->StreamTrajectories(&big_context);
    v1::TrajectoryChunk c = chunk(version);
    c.mutable_observations()->mutable_data()->append(2 << 20, '\0');
    big_stream->Write(c);
    v1::ChunkAck ack;
    EXPECT_FALSE(big_stream->Read(&ack));
    EXPECT_EQ(big_stream->Finish().error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  }

  // Training went on meanwhile.
  const size_t before = ReadCurves(dir).size();
  EXPECT_TRUE(WaitFor([&] { return ReadCurves(dir).size() > before + 2; }, 90))
      << Tail(dir + "/learner.log");
  const std::string metrics_address = [&] {
    std::string a = ReadFileOrDie(dir + "/metrics.address");
    a.erase(a.find_last_not_of("\n") + 1);
    return a;
  }();
  std::optional<std::string> page;
  ASSERT_TRUE(WaitFor(
      [&] {
        page = HttpGet(metrics_address, "/metrics");
        return page.has_value() &&
               LabelledCounter(*page, "crowdrl_learner_chunks_dropped_total", "too_large") >= 1;
      },
      10));
  const std::string name = "crowdrl_learner_chunks_dropped_total";
  EXPECT_EQ(LabelledCounter(*page, name, "invalid_tensor"), 5);
  EXPECT_EQ(LabelledCounter(*page, name, "too_large"), 1);
  EXPECT_EQ(LabelledCounter(*page, name, "unknown_lease"), 1);
  EXPECT_EQ(LabelledCounter(*page, name, "slot_mismatch"), 1);
  EXPECT_EQ(LabelledCounter(*page, name, "future_version"), 1);
  EXPECT_EQ(LabelledCounter(*page, name, "duplicate_sequence"), 1);
  EXPECT_GE(LabelledCounter(*page, name, "stale_version"), 1);

  learner->Signal(SIGTERM);
  ASSERT_EQ(learner->Wait(60), std::optional<int>(0)) << Tail(dir + "/learner.log");
  const auto summary = ReadJson(dir + "/summary.json");
  const auto& rejected = Field(summary, "rejected");
  EXPECT_EQ(Num(rejected, "invalid_tensor"), 5);
  EXPECT_EQ(Num(rejected, "too_large"), 1);
  EXPECT_EQ(Num(rejected, "unknown_lease"), 1);
  EXPECT_EQ(Num(rejected, "slot_mismatch"), 1);
  EXPECT_EQ(Num(rejected, "future_version"), 1);
  EXPECT_EQ(Num(rejected, "duplicate_sequence"), 1);
  EXPECT_GE(Num(Field(summary, "dropped"), "stale_version"), 1);
  actor->Signal(SIGTERM);
  EXPECT_EQ(actor->Wait(30), std::optional<int>(0)) << Tail(dir + "/actor.log");
}

TEST(FaultsTest, PausedLearnerIsWaitedOutAndActorsRejoin) {
  const std::string dir = MakeTempDir("sigstop");
  auto learner = ChildProcess::Start(
      Quick({"learner", "--listen=127.0.0.1:0", "--run_dir=" + dir},
            {"ppo.total_env_steps=4800", "distributed.envs_per_actor=8",
             "distributed.rpc_timeout_s=2", "distributed.reconnect_max_s=1"}),
      dir + "/learner.log");
  const std::string address = WaitForLearnerAddress(dir);
  ASSERT_FALSE(address.empty()) << Tail(dir + "/learner.log");
  std::vector<std::unique_ptr<ChildProcess>> actors;
  for (int i = 0; i < 2; ++i) {
    actors.push_back(ChildProcess::Start(
        {"actor", "--learner=" + address, absl::StrCat("--out=", dir, "/actor-", i, ".json")},
        absl::StrCat(dir, "/actor-", i, ".log")));
  }
  // Both actors in a session (one alone can drive sync training with
  // send_more) and training under way.
  auto registered = [&](int i) {
    const std::string log = absl::StrCat(dir, "/actor-", i, ".log");
    return fs::exists(log) && absl::StrContains(ReadFileOrDie(log), "registered:");
  };
  ASSERT_TRUE(WaitFor(
      [&] { return registered(0) && registered(1) && ReadCurves(dir).size() >= 2; }, 120))
      << Tail(dir + "/learner.log");
  learner->Signal(SIGSTOP);
  // Both actors notice (no version within rpc_timeout_s, then Register times
  // out) and go into their reconnect loop.
  auto reconnecting = [&](int i) {
    const std::string log = absl::StrCat(dir, "/actor-", i, ".log");
    return fs::exists(log) && absl::StrContains(ReadFileOrDie(log), "reconnecting in");
  };
  const bool noticed = WaitFor([&] { return reconnecting(0) && reconnecting(1); }, 30);
  learner->Signal(SIGCONT);
  ASSERT_TRUE(noticed) << Tail(dir + "/actor-0.log") << Tail(dir + "/actor-1.log");

  ASSERT_EQ(learner->Wait(180), std::optional<int>(0)) << Tail(dir + "/learner.log");
  for (int i = 0; i < 2; ++i) {
    ASSERT_EQ(actors[i]->Wait(60), std::optional<int>(0))
        << Tail(absl::StrCat(dir, "/actor-", i, ".log"));
    const auto a = ReadJson(absl::StrCat(dir, "/actor-", i, ".json"));
    EXPECT_GE(Num(a, "reconnects"), 1);
    EXPECT_TRUE(Field(a, "training_done").bool_value());
  }
  const auto summary = ReadJson(dir + "/summary.json");
  EXPECT_EQ(Num(summary, "updates"), 10);
  EXPECT_EQ(Num(summary, "env_steps"), 4800);
  const auto curves = ReadCurves(dir);
  ASSERT_EQ(curves.size(), 10u);
  for (size_t i = 0; i < curves.size(); ++i) EXPECT_EQ(curves[i].at("update"), i + 1);
}

TEST(FaultsTest, CorruptNewestCheckpointFallsBackToThePreviousOne) {
  const std::string dir = MakeTempDir("corrupt_ckpt");
  const std::vector<std::string> args =
      Quick({"train", "--actors=2", "--skip_eval", "--run_dir=" + dir},
            {"ppo.total_env_steps=9600", "checkpoint.every_updates=2", "checkpoint.keep_last=5"});
  auto train = ChildProcess::Start(args, dir + "/train.log");
  ASSERT_TRUE(WaitFor([&] { return fs::exists(dir + "/checkpoints/ckpt-000000006.pt"); }, 180))
      << Tail(dir + "/train.log");
  std::vector<int> actor_pids;
  for (int i = 0; i < 2; ++i) {
    actor_pids.push_back(
        std::stoi(ReadFileOrDie(dir + "/actors/actor-" + std::to_string(i) + ".pid")));
  }
  train->Signal(SIGKILL);
  ASSERT_EQ(train->Wait(30), std::optional<int>(128 + SIGKILL));
  // Its actors follow it (--parent_pid): none is left reconnecting forever.
  for (const int pid : actor_pids) {
    EXPECT_TRUE(WaitFor([&] { return ProcessGone(pid); }, 30))
        << "actor " << pid << " outlived train";
  }

  // Cut the newest checkpoint in half, as a crash during a copy would.
  std::vector<std::string> checkpoints;
  for (const auto& e : fs::directory_iterator(dir + "/checkpoints")) {
    if (e.path().extension() == ".pt") checkpoints.push_back(e.path().string());
  }
  std::sort(checkpoints.begin(), checkpoints.end());
  ASSERT_GE(checkpoints.size(), 3u);
  const std::string newest = checkpoints.back();
  const std::string previous = checkpoints[checkpoints.size() - 2];
  fs::resize_file(newest, fs::file_size(newest) / 2);

  std::vector<std::string> resume = args;
  resume.push_back("--resume");
  const CommandResult r = RunCrowdrl(resume, 240);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(absl::StrContains(r.err, newest + " is corrupt or truncated")) << r.err;
  EXPECT_TRUE(absl::StrContains(r.err, "resuming from " + previous)) << r.err;
  EXPECT_TRUE(fs::exists(newest + ".unusable"));
  const auto summary = ReadJson(dir + "/summary.json");
  EXPECT_TRUE(Field(summary, "resumed").bool_value());
  EXPECT_EQ(Num(summary, "updates"), 20);
  EXPECT_EQ(Num(summary, "env_steps"), 9600);
  const auto curves = ReadCurves(dir);
  ASSERT_EQ(curves.size(), 20u);
  for (size_t i = 0; i < curves.size(); ++i) EXPECT_EQ(curves[i].at("update"), i + 1);

  // With every checkpoint unreadable, resuming fails and says why.
  for (const auto& e : fs::directory_iterator(dir + "/checkpoints")) {
    if (e.path().extension() == ".pt") fs::resize_file(e.path(), 100);
  }
  const CommandResult none = RunCrowdrl(resume, 120);
  EXPECT_NE(none.exit_code, 0);
  EXPECT_TRUE(absl::StrContains(none.err, "no usable checkpoint in " + dir + "/checkpoints"))
      << none.err;
}

// Issue 14 item 8: a resumed run that dies without writing its summary (a
// second SIGTERM exits at once) must not leave the previous process's
// summary.json beside a longer curves.csv.
TEST(FaultsTest, AResumedRunThatDiesLeavesNoStaleSummary) {
  const std::string dir = MakeTempDir("stale_summary");
  const std::vector<std::string> args =
      Quick({"train", "--actors=1", "--skip_eval", "--run_dir=" + dir},
            {"ppo.total_env_steps=2400", "checkpoint.every_updates=2"});
  const CommandResult first = RunCrowdrl(args, 240);
  ASSERT_EQ(first.exit_code, 0) << first.err;
  EXPECT_EQ(Num(ReadJson(dir + "/summary.json"), "updates"), 5);

  std::vector<std::string> resume =
      Quick({"train", "--actors=1", "--skip_eval", "--run_dir=" + dir, "--resume"},
            {"ppo.total_env_steps=100000000", "checkpoint.every_updates=2"});
  auto train = ChildProcess::Start(resume, dir + "/resume.log");
  ASSERT_TRUE(WaitFor([&] { return ReadCurves(dir).size() >= 8; }, 180))
      << Tail(dir + "/resume.log");
  EXPECT_FALSE(fs::exists(dir + "/summary.json")) << "the first process's summary is still there";
  train->Signal(SIGTERM);
  train->Signal(SIGTERM);
  const std::optional<int> code = train->Wait(60);
  ASSERT_TRUE(code.has_value());
  // Either it died at the second signal (no summary) or it had finished
  // stopping in between (a summary of this process).
  if (fs::exists(dir + "/summary.json")) {
    EXPECT_EQ(Num(ReadJson(dir + "/summary.json"), "updates"),
              static_cast<double>(ReadCurves(dir).size()));
  } else {
    EXPECT_EQ(*code, 128 + SIGTERM);
  }
}

// Starts a learner (sync, one actor fills an update) and an actor; returns
// once checkpoint 2 exists.
struct RunningPair {
  std::unique_ptr<ChildProcess> learner, actor;
};

RunningPair StartPair(const std::string& dir, const std::vector<std::string>& learner_prefix) {
  std::vector<std::string> argv = learner_prefix;
  const std::vector<std::string> rest =
      Quick({"learner", "--listen=127.0.0.1:0", "--run_dir=" + dir + "/run"},
            {"ppo.total_env_steps=100000000", "ppo.num_envs=8", "distributed.envs_per_actor=8",
             "checkpoint.every_updates=2", "distributed.reconnect_max_s=1"});
  RunningPair pair;
  if (argv.empty()) {
    pair.learner = ChildProcess::Start(rest, dir + "/learner.log");
  } else {
    argv.push_back(CrowdrlBinary());
    argv.insert(argv.end(), rest.begin(), rest.end());
    pair.learner = ChildProcess::StartProgram(argv, dir + "/learner.log");
  }
  const std::string address = WaitForLearnerAddress(dir + "/run");
  if (address.empty()) return pair;
  pair.actor = ChildProcess::Start({"actor", "--learner=" + address}, dir + "/actor.log");
  return pair;
}

TEST(FaultsTest, UnwritableRunDirectoryStopsTheLearnerAndActorsWait) {
  // At start: the run directory cannot be created.
  {
    const std::string dir = MakeTempDir("unwritable_start");
    std::ofstream(dir + "/file") << "x";
    const CommandResult r =
        RunCrowdrl({"learner", "--listen=127.0.0.1:0", "--run_dir=" + dir + "/file/run"}, 60);
    EXPECT_NE(r.exit_code, 0);
    EXPECT_TRUE(absl::StrContains(r.err, dir + "/file/run")) << r.err;
  }
  // Mid-run: checkpoints/ is replaced by a file, so the next checkpoint fails.
  const std::string dir = MakeTempDir("unwritable_mid");
  RunningPair pair = StartPair(dir, {});
  ASSERT_NE(pair.actor, nullptr) << Tail(dir + "/learner.log");
  const std::string checkpoints = dir + "/run/checkpoints";
  ASSERT_TRUE(WaitFor([&] { return fs::exists(checkpoints + "/ckpt-000000002.pt"); }, 120))
      << Tail(dir + "/learner.log");
  fs::remove_all(checkpoints);
  std::ofstream(checkpoints) << "not a directory";
  ASSERT_EQ(pair.learner->Wait(120), std::optional<int>(1)) << Tail(dir + "/learner.log");
  const std::string log = ReadFileOrDie(dir + "/learner.log");
  EXPECT_TRUE(absl::StrContains(log, "crowdrl learner: stopping:")) << log;
  EXPECT_TRUE(absl::StrContains(log, checkpoints + "/ckpt-000000004.pt")) << log;
  const auto summary = ReadJson(dir + "/run/summary.json");
  EXPECT_TRUE(absl::StrContains(Field(summary, "status").string_value(), "ckpt-000000004.pt"));
  // The actor was not told the run finished: it waits for a learner.
  std::this_thread::sleep_for(std::chrono::seconds(3));
  EXPECT_FALSE(pair.actor->Wait(0.1).has_value()) << Tail(dir + "/actor.log");
  EXPECT_FALSE(absl::StrContains(ReadFileOrDie(dir + "/actor.log"), "finished the run"));
  EXPECT_TRUE(absl::StrContains(ReadFileOrDie(dir + "/actor.log"), "reconnecting in"));
  pair.actor->Signal(SIGTERM);
  EXPECT_EQ(pair.actor->Wait(30), std::optional<int>(0)) << Tail(dir + "/actor.log");
}

TEST(FaultsTest, FullDiskStopsTheLearnerNamingTheCheckpoint) {
  // A 256 KiB file-size limit: small files fit, a checkpoint does not
  // (EFBIG, as on a full disk; SIGXFSZ ignored so the write just fails).
  const std::string dir = MakeTempDir("full_disk");
  RunningPair pair = StartPair(dir, {"bash", "-c", "trap '' XFSZ; ulimit -f 256; exec \"$@\"",
                                     "bash"});
  ASSERT_NE(pair.actor, nullptr) << Tail(dir + "/learner.log");
  ASSERT_EQ(pair.learner->Wait(120), std::optional<int>(1)) << Tail(dir + "/learner.log");
  const std::string log = ReadFileOrDie(dir + "/learner.log");
  EXPECT_TRUE(absl::StrContains(log, "writing checkpoint " + dir +
                                         "/run/checkpoints/ckpt-000000002.pt failed"))
      << log;
  EXPECT_FALSE(fs::exists(dir + "/run/checkpoints/ckpt-000000002.pt"));
  EXPECT_FALSE(fs::exists(dir + "/run/checkpoints/ckpt-000000002.pt.tmp"));
  pair.actor->Signal(SIGTERM);
  EXPECT_EQ(pair.actor->Wait(30), std::optional<int>(0)) << Tail(dir + "/actor.log");
}

}  // namespace
}  // namespace crowdrl::testing
