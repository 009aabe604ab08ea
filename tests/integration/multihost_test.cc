// "Several hosts" on one machine: the learner bound to 127.0.0.2, actors
// with their metrics on 127.0.0.3 and 127.0.0.4, connecting to the learner
// by address. Training progresses, and each process's metrics are served at
// its own address only. Also: a restarted learner given the same --config
// with --resume continues the run (what a restarted pod does), a changed
// --config is refused, and so is a second learner on a run directory in use.
#include <signal.h>

#include <filesystem>
#include <regex>
#include <string>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "tests/test_util.h"

namespace crowdrl::testing {
namespace {

namespace fs = std::filesystem;

std::string ReadTrimmed(const std::string& path) {
  return std::string(absl::StripAsciiWhitespace(ReadFileOrDie(path)));
}

// The metrics address an actor logged ("metrics on http://HOST:PORT/metrics").
std::string LoggedMetricsAddress(const std::string& log) {
  if (!fs::exists(log)) return "";
  std::smatch m;
  const std::string text = ReadFileOrDie(log);
  return std::regex_search(text, m, std::regex("metrics on http://([0-9.]+:[0-9]+)/metrics"))
             ? m[1].str()
             : "";
}

int Counter(const std::string& page, const std::string& name) {
  std::smatch m;
  if (!std::regex_search(page, m, std::regex("\n" + name + " ([0-9.e+]+)"))) return -1;
  return static_cast<int>(std::stod(m[1].str()));
}

TEST(MultiHostTest, LearnerAndActorsOnTheirOwnLoopbackAddresses) {
  const std::string dir = MakeTempDir("multihost");
  const std::string run = dir + "/run";
  auto learner = ChildProcess::Start(
      {"learner", "--listen=127.0.0.2:0", "--run_dir=" + run, "--metrics_address=127.0.0.2:0",
       "--set", "env.human_num=3", "--set", "ppo.total_env_steps=9600", "--set",
       "distributed.envs_per_actor=8"},
      dir + "/learner.log");
  ASSERT_TRUE(WaitFor([&] { return fs::exists(run + "/learner.address") &&
                                   fs::exists(run + "/metrics.address"); },
                      60))
      << ReadFileOrDie(dir + "/learner.log");
  const std::string address = ReadTrimmed(run + "/learner.address");
  const std::string learner_metrics = ReadTrimmed(run + "/metrics.address");
  ASSERT_TRUE(absl::StartsWith(address, "127.0.0.2:")) << address;
  ASSERT_TRUE(absl::StartsWith(learner_metrics, "127.0.0.2:")) << learner_metrics;

  std::vector<std::unique_ptr<ChildProcess>> actors;
  for (const char* host : {"127.0.0.3", "127.0.0.4"}) {
    actors.push_back(ChildProcess::Start(
        {"actor", "--learner=" + address, absl::StrCat("--metrics_address=", host, ":0")},
        absl::StrCat(dir, "/actor-", host, ".log")));
  }
  std::vector<std::string> actor_metrics(2);
  for (int i = 0; i < 2; ++i) {
    const std::string log = absl::StrCat(dir, "/actor-", i == 0 ? "127.0.0.3" : "127.0.0.4", ".log");
    ASSERT_TRUE(WaitFor([&] { return !LoggedMetricsAddress(log).empty(); }, 60));
    actor_metrics[i] = LoggedMetricsAddress(log);
  }
  EXPECT_TRUE(absl::StartsWith(actor_metrics[0], "127.0.0.3:")) << actor_metrics[0];
  EXPECT_TRUE(absl::StartsWith(actor_metrics[1], "127.0.0.4:")) << actor_metrics[1];

  // Training progresses: the learner's update counter grows while the actors'
  // accepted-chunk counters do, each page read at its own address.
  int updates = -1;
  ASSERT_TRUE(WaitFor(
      [&] {
        const auto page = HttpGet(learner_metrics, "/metrics");
        updates = page.has_value() ? Counter(*page, "crowdrl_learner_updates_total") : -1;
        return updates >= 3;
      },
      90))
      << ReadFileOrDie(dir + "/learner.log");
  for (const std::string& a : actor_metrics) {
    const auto page = HttpGet(a, "/metrics");
    ASSERT_TRUE(page.has_value()) << a;
    EXPECT_NE(page->find("crowdrl_actor_chunks_accepted_total"), std::string::npos) << a;
    // Bound to its own address: the same port on another loopback address
    // is not this process.
    const std::string port = a.substr(a.rfind(':'));
    const auto elsewhere = HttpGet("127.0.0.1" + port, "/metrics", 1);
    EXPECT_TRUE(!elsewhere.has_value() ||
                elsewhere->find("crowdrl_actor_chunks_accepted_total") == std::string::npos);
  }
  const auto learner_page = HttpGet(learner_metrics, "/metrics");
  ASSERT_TRUE(learner_page.has_value());
  EXPECT_GE(Counter(*learner_page, "crowdrl_learner_connected_actors"), 1);

  // The run finishes by itself: 9,600 env steps = 20 updates of 16 envs x 30.
  const auto learner_exit = learner->Wait(120);
  ASSERT_TRUE(learner_exit.has_value());
  EXPECT_EQ(*learner_exit, 0) << ReadFileOrDie(dir + "/learner.log");
  for (auto& a : actors) {
    const auto code = a->Wait(30);
    ASSERT_TRUE(code.has_value());
    EXPECT_EQ(*code, 0);
  }
  const std::string curves = ReadFileOrDie(run + "/curves.csv");
  EXPECT_EQ(std::count(curves.begin(), curves.end(), '\n'), 1 + 20);
}

TEST(MultiHostTest, RestartedLearnerWithTheSameConfigResumes) {
  const std::string dir = MakeTempDir("restart_same_config");
  const std::string run = dir + "/run";
  const std::string config = dir + "/run.textproto";
  {
    std::FILE* f = std::fopen(config.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("env { human_num: 3 }\nppo { total_env_steps: 96000 }\n"
               "checkpoint { every_updates: 1 }\n", f);
    std::fclose(f);
  }
  const std::vector<std::string> args = {"learner", "--listen=127.0.0.1:0", "--run_dir=" + run,
                                         "--resume", "--config=" + config,
                                         "--metrics_address="};
  auto first = ChildProcess::Start(args, dir + "/first.log");
  ASSERT_TRUE(WaitFor([&] { return fs::exists(run + "/learner.address"); }, 60));
  auto actor = ChildProcess::Start(
      {"actor", "--learner=" + ReadTrimmed(run + "/learner.address"), "--metrics_address=",
       "--envs=16"},
      dir + "/actor.log");
  ASSERT_TRUE(WaitFor([&] { return fs::exists(run + "/checkpoints/ckpt-000000002.pt"); }, 90))
      << ReadFileOrDie(dir + "/first.log");
  // While it runs, a second learner on the same run directory is refused.
  const CommandResult twice = RunCrowdrl(args, 60);
  EXPECT_EQ(twice.exit_code, 1);
  EXPECT_NE(twice.err.find("in use by another learner"), std::string::npos) << twice.err;
  first->Signal(SIGTERM);  // what Kubernetes sends before restarting the pod
  const auto code = first->Wait(60);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << ReadFileOrDie(dir + "/first.log");
  actor->Signal(SIGTERM);
  actor->Wait(30);

  // The same arguments again: accepted, and the run continues.
  fs::remove(run + "/learner.address");
  auto second = ChildProcess::Start(args, dir + "/second.log");
  ASSERT_TRUE(WaitFor([&] { return fs::exists(run + "/learner.address"); }, 60))
      << ReadFileOrDie(dir + "/second.log");
  second->Signal(SIGTERM);
  const auto second_code = second->Wait(60);
  ASSERT_TRUE(second_code.has_value());
  EXPECT_EQ(*second_code, 0) << ReadFileOrDie(dir + "/second.log");
  EXPECT_NE(ReadFileOrDie(dir + "/second.log").find("resum"), std::string::npos)
      << ReadFileOrDie(dir + "/second.log");

  // A changed config is refused, naming the difference.
  {
    std::FILE* f = std::fopen(config.c_str(), "a");
    ASSERT_NE(f, nullptr);
    std::fputs("env { human_num: 5 }\n", f);
    std::fclose(f);
  }
  const CommandResult changed = RunCrowdrl(args, 60);
  EXPECT_EQ(changed.exit_code, 2);
  EXPECT_NE(changed.err.find("--config differs"), std::string::npos) << changed.err;
  EXPECT_NE(changed.err.find("human_num"), std::string::npos) << changed.err;
}

}  // namespace
}  // namespace crowdrl::testing
