// crowdrl train / learner / actor / bench train: the distributed
// actor-learner, run as one command on this machine or as separate parts.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "absl/flags/flag.h"
#include "google/protobuf/util/message_differencer.h"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "actor/actor.h"
#include "cli/commands.h"
#include "cli/flags.h"
#include "cli/output.h"
#include "cli/process.h"
#include "common/config.h"
#include "common/files.h"
#include "common/security.h"
#include "common/json_writer.h"
#include "common/signals.h"
#include "common/stopwatch.h"
#include "common/utc_time.h"
#include "env/seeds.h"
#include "common/status_macros.h"
#include "experiments/results.h"
#include "learner/checkpoint.h"
#include "learner/learner.h"
#include "policy/policy.h"

extern char** environ;

namespace crowdrl::cli {
namespace {

using Clock = SteadyClock;

// "12,480/96,000 env steps (13%) | 2,104 steps/s | update 26 (v26) | return
// -4.21, SR 0.03 over 100 episodes | 2 actors | ETA 40 s"
std::string ProgressLine(const learner::LearnerProgress& p) {
  const double left = static_cast<double>(p.budget_env_steps - p.counters.env_steps);
  return absl::StrFormat(
      "%s/%s env steps (%.0f%%) | %s steps/s | update %d (v%d) | return %.2f, SR %.2f over "
      "%d episodes | %d actors | ETA %s",
      Thousands(p.counters.env_steps), Thousands(p.budget_env_steps),
      100.0 * p.counters.env_steps / std::max<int64_t>(1, p.budget_env_steps),
      Thousands(static_cast<int64_t>(p.env_steps_per_s)), p.counters.updates,
      p.counters.policy_version, p.recent_return, p.recent_success, p.recent_episodes,
      p.connected_actors, Duration(left / std::max(1e-9, p.env_steps_per_s)));
}

// Prints a progress line at most every `interval_s` (and for the first update).
std::function<void(const learner::LearnerProgress&)> ProgressPrinter(const std::string& prefix,
                                                                     double interval_s) {
  auto last = std::make_shared<std::optional<Clock::time_point>>();
  return [prefix, interval_s, last](const learner::LearnerProgress& p) {
    if (last->has_value() && SecondsSince(**last) < interval_s) return;
    *last = Clock::now();
    std::fprintf(stderr, "%s: %s\n", prefix.c_str(), ProgressLine(p).c_str());
  };
}

// The run config: on --resume with a checkpoint in run_dir, the checkpoint's
// config with --set on top (a --config must describe that same config); else
// default < --config < --set < extra.
absl::StatusOr<v1::RunConfig> RunConfigFor(const CommandContext& context,
                                           const std::string& run_dir,
                                           const std::vector<std::string>& extra) {
  if (absl::GetFlag(FLAGS_resume)) {
    const std::optional<std::string> newest = learner::LatestCheckpoint(run_dir);
    if (newest.has_value()) {
      // The config of the newest checkpoint that reads back (the learner sets
      // unreadable ones aside and resumes from the same one).
      learner::CheckpointContents stored;
      std::vector<learner::FailedCheckpoint> failed;
      CROWDRL_ASSIGN_OR_RETURN(
          const std::string latest_path,
          learner::LoadNewestUsable(
              run_dir + "/checkpoints",
              [&stored](const std::string& path) -> absl::Status {
                CROWDRL_ASSIGN_OR_RETURN(stored, learner::LoadCheckpoint(path));
                return absl::OkStatus();
              },
              &failed));
      const std::string* latest = &latest_path;
      std::vector<std::string> overrides = context.overrides;
      overrides.insert(overrides.end(), extra.begin(), extra.end());
      CROWDRL_ASSIGN_OR_RETURN(v1::RunConfig resumed, OverrideRunConfig(stored.config, overrides));
      if (!absl::GetFlag(FLAGS_config).empty()) {
        // A restarted container passes the same --config again: accepted when
        // it describes the run being resumed (the actor split aside).
        CROWDRL_ASSIGN_OR_RETURN(v1::RunConfig given, LoadConfig(context, extra));
        v1::RunConfig a = resumed;
        a.mutable_distributed()->clear_envs_per_actor();
        given.mutable_distributed()->clear_envs_per_actor();
        std::string diff;
        google::protobuf::util::MessageDifferencer differ;
        differ.ReportDifferencesToString(&diff);
        if (!differ.Compare(given, a)) {
          return absl::InvalidArgumentError(absl::StrCat(
              "--resume continues with the checkpoint's config (", *latest,
              "), and --config differs from it; change the run with --set, or drop --config. "
              "Differences (--config first):\n",
              diff));
        }
      }
      return resumed;
    }
  }
  return LoadConfig(context, extra);
}

// One supervised actor process of a local run.
struct ActorProcess {
  int index = 0;
  std::string metrics_address;          // as configured (port 0: pick one)
  std::string started_metrics_address;  // as passed to the running process
  pid_t pid = -1;
  int starts = 0;
  bool exited_ok = false;
};

class LocalLauncher {
 public:
  // metrics_address: the learner's; actors get the next ports (or port 0).
  LocalLauncher(std::string run_dir, int port, int actors, const std::string& metrics_address)
      : run_dir_(std::move(run_dir)), port_(port), processes_(actors) {
    for (int i = 0; i < actors; ++i) {
      processes_[i].index = i;
      processes_[i].metrics_address = ActorMetricsAddress(metrics_address, i);
    }
  }

  // "" (off), HOST:0 (a free port, chosen at each start) or HOST:P+1+i.
  static std::string ActorMetricsAddress(const std::string& learner_address, int i) {
    if (learner_address.empty()) return "";
    const size_t colon = learner_address.rfind(':');
    int port = 0;
    if (colon == std::string::npos ||
        !absl::SimpleAtoi(learner_address.substr(colon + 1), &port) || port == 0) {
      return colon == std::string::npos ? "" : learner_address.substr(0, colon) + ":0";
    }
    return absl::StrCat(learner_address.substr(0, colon), ":", port + 1 + i);
  }
  // HOST:0 -> HOST:<a port free right now>, so that it can be printed.
  static std::string Concrete(const std::string& address) {
    if (!absl::EndsWith(address, ":0")) return address;
    const std::string host = address.substr(0, address.size() - 2);
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    socklen_t len = sizeof(addr);
    int port = 0;
    if (::inet_pton(AF_INET, host.c_str(), &addr.sin_addr) == 1 &&
        ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0 &&
        ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0) {
      port = ntohs(addr.sin_port);
    }
    ::close(fd);
    return absl::StrCat(host, ":", port);
  }
  // The addresses the actors were started with.
  std::vector<std::string> ActorMetricsAddresses() const {
    std::vector<std::string> out;
    for (const ActorProcess& p : processes_) out.push_back(p.started_metrics_address);
    return out;
  }
  ~LocalLauncher() { Stop(0.0); }

  absl::Status Start() {
    CROWDRL_RETURN_IF_ERROR(MakeDirectories(run_dir_ + "/logs"));
    CROWDRL_RETURN_IF_ERROR(MakeDirectories(run_dir_ + "/actors"));
    for (ActorProcess& p : processes_) CROWDRL_RETURN_IF_ERROR(Spawn(p));
    supervisor_ = std::thread([this] { Supervise(); });
    return absl::OkStatus();
  }

  // After the learner finished: actors exit on their own (training_done);
  // after `grace_s` the rest get SIGTERM, then SIGKILL.
  void Stop(double grace_s) {
    finishing_ = true;
    if (supervisor_.joinable()) supervisor_.join();
    const Clock::time_point start = Clock::now();
    bool termed = false;
    while (true) {
      bool alive = false;
      for (ActorProcess& p : processes_) {
        if (p.pid <= 0) continue;
        int status = 0;
        if (waitpid(p.pid, &status, WNOHANG) == p.pid) {
          p.exited_ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
          p.pid = -1;
        } else {
          alive = true;
        }
      }
      if (!alive) break;
      if (!termed && SecondsSince(start) > grace_s) {
        for (ActorProcess& p : processes_) {
          if (p.pid > 0) kill(p.pid, SIGTERM);
        }
        termed = true;
      }
      if (SecondsSince(start) > grace_s + 10.0) {
        for (ActorProcess& p : processes_) {
          if (p.pid > 0) kill(p.pid, SIGKILL);
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  int restarts() const { return restarts_.load(); }

 private:
  absl::Status Spawn(ActorProcess& p) {
    const std::string exe = SelfExe();
    const std::string log = absl::StrCat(run_dir_, "/logs/actor-", p.index, ".log");
    p.started_metrics_address = Concrete(p.metrics_address);
    std::vector<std::string> args = {
        exe, "actor", absl::StrCat("--learner=127.0.0.1:", port_),
        absl::StrCat("--out=", run_dir_, "/actors/actor-", p.index, "-", p.starts, ".json"),
        "--metrics_address=" + p.started_metrics_address,
        absl::StrCat("--parent_pid=", getpid())};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND,
                                     0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    pid_t pid = -1;
    const int rc = posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) {
      return absl::InternalError(absl::StrCat("cannot start ", exe, ": ", std::strerror(rc)));
    }
    p.pid = pid;
    p.starts += 1;
    return WriteFileAtomically(absl::StrCat(run_dir_, "/actors/actor-", p.index, ".pid"),
                               absl::StrCat(pid, "\n"));
  }

  // Replaces actors that die while the run goes on.
  void Supervise() {
    constexpr int kMaxStarts = 20;
    while (!finishing_) {
      for (ActorProcess& p : processes_) {
        if (p.pid <= 0) continue;
        int status = 0;
        if (waitpid(p.pid, &status, WNOHANG) != p.pid) continue;
        const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
        p.pid = -1;
        p.exited_ok = ok;
        if (ok || finishing_) continue;
        const std::string how = WIFSIGNALED(status)
                                    ? absl::StrCat("was killed by signal ", WTERMSIG(status))
                                    : absl::StrCat("exited with code ", WEXITSTATUS(status));
        if (p.starts >= kMaxStarts) {
          std::fprintf(stderr, "crowdrl train: actor %d %s; %d starts, not restarting\n",
                       p.index, how.c_str(), p.starts);
          continue;
        }
        restarts_ += 1;
        const absl::Status spawned = Spawn(p);
        std::fprintf(stderr, "crowdrl train: actor %d %s; starting a replacement%s\n", p.index,
                     how.c_str(),
                     p.started_metrics_address.empty()
                         ? ""
                         : absl::StrCat(" (metrics on ", p.started_metrics_address, ")").c_str());
        if (!spawned.ok()) {
          std::fprintf(stderr, "crowdrl train: %s\n", std::string(spawned.message()).c_str());
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }

  std::string run_dir_;
  int port_;
  std::vector<ActorProcess> processes_;
  std::thread supervisor_;
  std::atomic<bool> finishing_{false};
  std::atomic<int> restarts_{0};
};

struct LocalRunResult {
  learner::LearnerProgress final;
  std::string last_checkpoint;
  int actor_restarts = 0;
  // Steady state: between the first and the last update.
  double steady_env_steps_per_s = 0.0;
};

// distributed.envs_per_actor = ppo.num_envs / actors, checked.
absl::StatusOr<std::string> SplitEnvs(const v1::RunConfig& config, int actors) {
  if (actors < 1 || actors > 256) {
    return absl::InvalidArgumentError(absl::StrCat("--actors must be in [1, 256], got ", actors));
  }
  const int envs = config.ppo().num_envs();
  if (envs % actors != 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "ppo.num_envs (", envs, ") must be a multiple of --actors (", actors,
        ") so that every actor runs the same number of envs"));
  }
  return absl::StrCat("distributed.envs_per_actor=", envs / actors);
}

absl::StatusOr<LocalRunResult> RunLocal(const v1::RunConfig& config, const std::string& run_dir,
                                        int actors, bool resume, const std::string& prefix,
                                        double progress_interval_s) {
  learner::LearnerOptions options;
  options.run_dir = run_dir;
  options.listen = "127.0.0.1:0";
  options.resume = resume;
  options.wait_for_actors = actors;
  options.torch_threads = absl::GetFlag(FLAGS_torch_threads);
  options.metrics_address = absl::GetFlag(FLAGS_metrics_address);
  auto printer = ProgressPrinter(prefix, progress_interval_s);
  auto first = std::make_shared<std::optional<learner::LearnerProgress>>();
  auto last = std::make_shared<learner::LearnerProgress>();
  options.on_update = [printer, first, last](const learner::LearnerProgress& p) {
    if (!first->has_value()) *first = p;
    *last = p;
    printer(p);
  };
  CROWDRL_ASSIGN_OR_RETURN(std::unique_ptr<learner::Learner> learner,
                           learner::Learner::Create(config, options));
  std::fprintf(stderr, "%s: learner on 127.0.0.1:%d, %d actors x %d envs, %s mode, run dir %s\n",
               prefix.c_str(), learner->port(), actors,
               config.distributed().envs_per_actor(), config.distributed().mode().c_str(),
               run_dir.c_str());
  LocalLauncher launcher(run_dir, learner->port(), actors, options.metrics_address);
  CROWDRL_RETURN_IF_ERROR(launcher.Start());
  if (!options.metrics_address.empty()) {
    std::fprintf(stderr, "%s: metrics: learner http://%s/metrics; actors %s\n", prefix.c_str(),
                 learner->metrics_address().c_str(),
                 absl::StrJoin(launcher.ActorMetricsAddresses(), ", ").c_str());
  }
  const absl::Status run = learner->Run();
  launcher.Stop(/*grace_s=*/15.0);
  CROWDRL_RETURN_IF_ERROR(run);
  LocalRunResult result;
  result.final = *last;
  result.last_checkpoint = learner->last_checkpoint();
  result.actor_restarts = launcher.restarts();
  if (first->has_value() && last->counters.updates > (*first)->counters.updates) {
    result.steady_env_steps_per_s =
        (last->counters.env_steps - (*first)->counters.env_steps) /
        std::max(1e-9, last->wall_s - (*first)->wall_s);
  }
  printer(*last);  // may be rate-limited; the summary below is not
  std::fprintf(stderr, "%s: finished: %s\n", prefix.c_str(), ProgressLine(*last).c_str());
  return result;
}

std::string DefaultRunDir() { return UtcNow("runs/train-%Y%m%d-%H%M%S"); }

// Runs `crowdrl eval` on the checkpoint in a child process (its table goes to
// our standard output).
absl::Status EvaluateCheckpoint(const std::string& checkpoint, const std::string& out) {
  std::vector<std::string> args = {SelfExe(), "eval", "--checkpoint=" + checkpoint,
                                    "--out=" + out};
  if (absl::GetFlag(FLAGS_cases) > 0) {
    args.push_back(absl::StrCat("--cases=", absl::GetFlag(FLAGS_cases)));
  }
  std::fflush(stdout);
  const absl::Status status = RunChild(args, ChildOptions{});
  if (!status.ok()) {
    return absl::InternalError(absl::StrCat("evaluating ", checkpoint, " failed: ",
                                            std::string(status.message())));
  }
  return absl::OkStatus();
}

// "success rate on 500 test cases at 5 humans: 0.000 untrained -> 0.61 trained".
absl::Status PrintBeforeAfter(const std::string& run_dir, const v1::EvalConfig& eval) {
  CROWDRL_ASSIGN_OR_RETURN(const experiments::EvalFile before,
                           experiments::ReadEvalFile(run_dir + "/eval_untrained.json"));
  CROWDRL_ASSIGN_OR_RETURN(const experiments::EvalFile after,
                           experiments::ReadEvalFile(run_dir + "/eval.json"));
  if (before.rows.empty() || after.rows.empty()) return absl::OkStatus();
  const uint32_t first = FirstEvalSeed(eval);
  const std::string cases =
      first == env::kTestSeedBase
          ? absl::StrCat(after.cases, " test cases")
          : absl::StrCat(after.cases, " cases from seed ", first);
  std::printf("\nsuccess rate on %s at %d humans: %.3f untrained -> %.3f trained\n",
              cases.c_str(), after.rows[0].humans, before.rows[0].m[experiments::kSr],
              after.rows[0].m[experiments::kSr]);
  return absl::OkStatus();
}

}  // namespace

absl::Status RunTrain(const CommandContext& context) {
  InstallStopSignalHandlers();
  std::string run_dir = absl::GetFlag(FLAGS_run_dir);
  if (run_dir.empty()) {
    if (absl::GetFlag(FLAGS_resume)) {
      return absl::InvalidArgumentError("--resume needs the --run_dir to continue");
    }
    run_dir = DefaultRunDir();
  }
  const int actors = absl::GetFlag(FLAGS_actors);
  CROWDRL_ASSIGN_OR_RETURN(v1::RunConfig config, RunConfigFor(context, run_dir, {}));
  CROWDRL_ASSIGN_OR_RETURN(const std::string split, SplitEnvs(config, actors));
  CROWDRL_ASSIGN_OR_RETURN(config, OverrideRunConfig(config, {split}));
  const bool eval_untrained =
      absl::GetFlag(FLAGS_eval_untrained) && !absl::GetFlag(FLAGS_skip_eval);
  const std::string untrained = run_dir + "/untrained.pt";
  if (eval_untrained && !std::filesystem::exists(untrained)) {
    // The learner's initial weights (the same seeded initialisation).
    CROWDRL_RETURN_IF_ERROR(MakeDirectories(run_dir));
    CROWDRL_ASSIGN_OR_RETURN(policy::ActorCritic initial, policy::MakeNetwork(config));
    CROWDRL_RETURN_IF_ERROR(learner::SaveCheckpoint(untrained, config, {}, initial, nullptr,
                                                    nullptr));
  }
  const Clock::time_point start = Clock::now();
  CROWDRL_ASSIGN_OR_RETURN(const LocalRunResult result,
                           RunLocal(config, run_dir, actors, absl::GetFlag(FLAGS_resume),
                                    "crowdrl train", 2.0));
  const double train_s = SecondsSince(start);
  if (StopRequested()) {
    std::fprintf(stderr, "crowdrl train: stopped; continue with --resume --run_dir=%s\n",
                 run_dir.c_str());
    return absl::OkStatus();
  }
  if (!absl::GetFlag(FLAGS_skip_eval) && !result.last_checkpoint.empty()) {
    if (eval_untrained) {
      std::fprintf(stderr, "crowdrl train: evaluating the untrained policy on the test cases\n");
      CROWDRL_RETURN_IF_ERROR(EvaluateCheckpoint(untrained, run_dir + "/eval_untrained.json"));
    }
    // The run directory: its best checkpoint when the learner kept one.
    std::fprintf(stderr, "crowdrl train: evaluating %s on the test cases\n", run_dir.c_str());
    CROWDRL_RETURN_IF_ERROR(EvaluateCheckpoint(run_dir, run_dir + "/eval.json"));
    if (eval_untrained) {
      CROWDRL_RETURN_IF_ERROR(PrintBeforeAfter(run_dir, config.eval()));
    }
  }
  std::fprintf(stderr,
               "crowdrl train: done in %s (training %s, %d actor restarts). Run directory %s: "
               "config.textproto, curves.csv, checkpoints/, logs/, summary.json%s\n",
               Duration(SecondsSince(start)).c_str(), Duration(train_s).c_str(),
               result.actor_restarts, run_dir.c_str(),
               absl::GetFlag(FLAGS_skip_eval) ? "" : ", eval.json");
  return absl::OkStatus();
}

namespace {

// The credential flags shared by the learner and the actor.
SecurityFiles SecurityFlags() {
  SecurityFiles files;
  files.cert = absl::GetFlag(FLAGS_tls_cert);
  files.key = absl::GetFlag(FLAGS_tls_key);
  files.ca = absl::GetFlag(FLAGS_tls_ca);
  files.token = absl::GetFlag(FLAGS_auth_token_file);
  return files;
}

}  // namespace

absl::Status RunLearner(const CommandContext& context) {
  InstallStopSignalHandlers();
  const std::string run_dir = absl::GetFlag(FLAGS_run_dir);
  if (run_dir.empty()) return absl::InvalidArgumentError("--run_dir is required");
  CROWDRL_ASSIGN_OR_RETURN(const v1::RunConfig config, RunConfigFor(context, run_dir, {}));
  learner::LearnerOptions options;
  options.run_dir = run_dir;
  options.listen = absl::GetFlag(FLAGS_listen);
  options.resume = absl::GetFlag(FLAGS_resume);
  options.torch_threads = absl::GetFlag(FLAGS_torch_threads);
  options.on_update = ProgressPrinter("crowdrl learner", 5.0);
  options.metrics_address = absl::GetFlag(FLAGS_metrics_address);
  CROWDRL_ASSIGN_OR_RETURN(ServerSecurity security, LoadServerSecurity(SecurityFlags()));
  const std::string host = options.listen.substr(0, options.listen.rfind(':'));
  const bool loopback = absl::StartsWith(host, "127.") || host == "localhost" || host == "[::1]";
  if (!security.tls && !security.token.empty()) {
    std::fprintf(stderr,
                 "crowdrl learner: warning: the shared token travels in clear text without TLS "
                 "(--tls_cert / --tls_key)\n");
  } else if (!security.tls && security.token.empty() && !loopback) {
    std::fprintf(stderr,
                 "crowdrl learner: warning: listening on %s in plaintext with no token: anyone "
                 "who reaches this port can join the run (docs/reliability.md, \"Who may "
                 "connect\")\n",
                 options.listen.c_str());
  }
  const std::string security_description = security.Describe();
  options.security = std::make_shared<const ServerSecurity>(std::move(security));
  CROWDRL_ASSIGN_OR_RETURN(std::unique_ptr<learner::Learner> learner,
                           learner::Learner::Create(config, options));
  const std::string address = absl::StrCat(host, ":", learner->port());
  CROWDRL_RETURN_IF_ERROR(WriteFileAtomically(run_dir + "/learner.address", address + "\n"));
  if (!options.metrics_address.empty()) {
    CROWDRL_RETURN_IF_ERROR(WriteFileAtomically(run_dir + "/metrics.address",
                                                learner->metrics_address() + "\n"));
    std::fprintf(stderr, "crowdrl learner: metrics on http://%s/metrics\n",
                 learner->metrics_address().c_str());
  }
  std::fprintf(stderr,
               "crowdrl learner: listening on %s (%s; %s mode, %d envs x %d steps per update, "
               "budget %s env steps)\n",
               address.c_str(), security_description.c_str(),
               config.distributed().mode().c_str(), config.ppo().num_envs(),
               config.ppo().num_steps(), Thousands(config.ppo().total_env_steps()).c_str());
  CROWDRL_RETURN_IF_ERROR(learner->Run());
  std::fprintf(stderr, "crowdrl learner: %s\n", ProgressLine(learner->progress()).c_str());
  return absl::OkStatus();
}

absl::Status RunActor(const CommandContext& context) {
  if (!context.overrides.empty()) {
    return absl::InvalidArgumentError(
        "an actor takes its config from the learner; pass --config / --set to the learner");
  }
  actor::ActorOptions options;
  options.learner_address = absl::GetFlag(FLAGS_learner);
  options.num_envs = absl::GetFlag(FLAGS_envs);
  options.summary_path = absl::GetFlag(FLAGS_out);
  options.metrics_address = absl::GetFlag(FLAGS_metrics_address);
  options.security = SecurityFlags();
  options.security.server_name = absl::GetFlag(FLAGS_tls_server_name);
  if (options.num_envs < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("--envs must be >= 0, got ", options.num_envs));
  }
  if (const int64_t parent = absl::GetFlag(FLAGS_parent_pid); parent != 0) {
    // SIGTERM when the parent dies: the actor's usual clean stop.
    if (prctl(PR_SET_PDEATHSIG, SIGTERM) != 0) {
      return absl::InternalError(absl::StrCat("prctl(PR_SET_PDEATHSIG): ", std::strerror(errno)));
    }
    if (getppid() != parent) {
      return absl::FailedPreconditionError(absl::StrCat(
          "--parent_pid=", parent, " is not this actor's parent (", getppid(),
          "): it has exited, or the flag is wrong"));
    }
  }
  actor::Actor actor(options);
  return actor.Run();
}

absl::Status RunBenchTrain(const CommandContext& context) {
  InstallStopSignalHandlers();
  const int actors = absl::GetFlag(FLAGS_actors);
  const int64_t steps = absl::GetFlag(FLAGS_steps) > 0 ? absl::GetFlag(FLAGS_steps) : 48000;
  const std::string base =
      absl::StrCat(std::filesystem::temp_directory_path().string(), "/crowdrl-bench-train-",
                   getpid());
  struct Row {
    std::string mode;
    LocalRunResult result;
    double wall_s;
    int envs;
    // Samples per second the PPO update alone consumes: E x T over the mean
    // update time of the run's curves (0 when unknown).
    double learner_bound = 0.0;
    int update_threads = 1;
  };
  std::vector<Row> rows;
  for (const std::string& mode : absl::GetFlag(FLAGS_modes)) {
    CROWDRL_ASSIGN_OR_RETURN(v1::RunConfig config,
                             LoadConfig(context, {absl::StrCat("distributed.mode=", mode),
                                                  absl::StrCat("ppo.total_env_steps=", steps),
                                                  "checkpoint.every_updates=0",
                                                  "checkpoint.every_seconds=0"}));
    CROWDRL_ASSIGN_OR_RETURN(const std::string split, SplitEnvs(config, actors));
    CROWDRL_ASSIGN_OR_RETURN(config, OverrideRunConfig(config, {split}));
    const std::string run_dir = absl::StrCat(base, "/", mode);
    std::error_code ec;
    std::filesystem::remove_all(run_dir, ec);
    const Clock::time_point start = Clock::now();
    CROWDRL_ASSIGN_OR_RETURN(LocalRunResult result,
                             RunLocal(config, run_dir, actors, false,
                                      absl::StrCat("crowdrl bench train (", mode, ")"), 5.0));
    Row row{mode, result, SecondsSince(start), config.distributed().envs_per_actor()};
    if (absl::StatusOr<experiments::Curves> curves =
            experiments::ReadCurves(run_dir + "/curves.csv");
        curves.ok() && curves->columns.count("update_seconds") > 0) {
      const std::vector<double>& u = curves->columns.at("update_seconds");
      double sum = 0.0;
      for (double v : u) sum += v;
      if (!u.empty() && sum > 0) {
        row.learner_bound = static_cast<double>(config.ppo().num_envs()) *
                            config.ppo().num_steps() * static_cast<double>(u.size()) / sum;
      }
    }
    row.update_threads = learner::UpdateThreads(config.ppo(), mode == "sync");
    rows.push_back(row);
    if (StopRequested()) break;
  }
  std::error_code ec;
  std::filesystem::remove_all(base, ec);
  std::string table =
      "| mode | actors | envs/actor | update threads | env steps | updates | wall (s) | "
      "env steps/s (whole run) | env steps/s (steady) | learner-only bound (env steps/s) | "
      "steady / bound | dropped chunks |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& r : rows) {
    int64_t dropped = 0;
    for (const auto& [reason, count] : r.result.final.dropped_by_reason) dropped += count;
    absl::StrAppendFormat(
        &table, "| %s | %d | %d | %d | %d | %d | %.1f | %.0f | %.0f | %.0f | %.2f | %d |\n",
        r.mode, actors, r.envs, r.update_threads, r.result.final.counters.env_steps,
        r.result.final.counters.updates, r.wall_s,
        r.result.final.counters.env_steps / std::max(1e-9, r.wall_s),
        r.result.steady_env_steps_per_s, r.learner_bound,
        r.learner_bound > 0 ? r.result.steady_env_steps_per_s / r.learner_bound : 0.0, dropped);
  }
  std::fputs(table.c_str(), stdout);
  const std::string out = absl::GetFlag(FLAGS_out);
  if (out.empty()) return absl::OkStatus();
  JsonWriter json;
  json.BeginObject().Field("actors", actors).Key("results").BeginArray();
  for (const Row& r : rows) {
    json.BeginObject()
        .Field("mode", r.mode)
        .Field("envs_per_actor", r.envs)
        .Key("env_steps").Int(r.result.final.counters.env_steps)
        .Key("updates").Int(r.result.final.counters.updates)
        .Field("wall_time_s", r.wall_s)
        .Field("env_steps_per_s", r.result.final.counters.env_steps / std::max(1e-9, r.wall_s))
        .Field("steady_env_steps_per_s", r.result.steady_env_steps_per_s)
        .Field("update_threads", r.update_threads)
        .Field("learner_only_env_steps_per_s", r.learner_bound)
        .EndObject();
  }
  json.EndArray().EndObject();
  return WriteText(out, json.str() + "\n");
}

}  // namespace crowdrl::cli
