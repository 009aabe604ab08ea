#include "cli/local_run.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/status/status.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "cli/flags.h"
#include "cli/process.h"
#include "common/files.h"
#include "common/status_macros.h"
#include "common/stopwatch.h"
#include "config/enum_spelling.h"

namespace crowdrl::cli {
namespace {

using Clock = SteadyClock;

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
    p.started_metrics_address = Concrete(p.metrics_address);
    ChildOptions child;
    child.log_path = absl::StrCat(run_dir_, "/logs/actor-", p.index, ".log");
    CROWDRL_ASSIGN_OR_RETURN(
        p.pid,
        StartChild({exe, "actor", absl::StrCat("--learner=127.0.0.1:", port_),
                    absl::StrCat("--out=", run_dir_, "/actors/actor-", p.index, "-", p.starts,
                                 ".json"),
                    "--metrics_address=" + p.started_metrics_address},
                   child));
    p.starts += 1;
    return WriteFileAtomically(absl::StrCat(run_dir_, "/actors/actor-", p.index, ".pid"),
                               absl::StrCat(p.pid, "\n"));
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
        const std::string how = DescribeExit(status);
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

}  // namespace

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

std::function<void(const learner::LearnerProgress&)> ProgressPrinter(const std::string& prefix,
                                                                     double interval_s) {
  auto last = std::make_shared<std::optional<Clock::time_point>>();
  return [prefix, interval_s, last](const learner::LearnerProgress& p) {
    if (last->has_value() && SecondsSince(**last) < interval_s) return;
    *last = Clock::now();
    std::fprintf(stderr, "%s: %s\n", prefix.c_str(), ProgressLine(p).c_str());
  };
}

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

absl::StatusOr<LocalRunResult> RunLocal(const v1::RunConfig& config,
                                        const LocalRunOptions& local) {
  const std::string& run_dir = local.run_dir;
  const std::string& prefix = local.prefix;
  const int actors = local.actors;
  learner::LearnerOptions options;
  options.run_dir = run_dir;
  options.listen = "127.0.0.1:0";
  options.resume = local.resume;
  options.wait_for_actors = actors;
  options.torch_threads = local.torch_threads;
  options.metrics_address = local.metrics_address;
  auto printer = ProgressPrinter(prefix, local.progress_interval_s);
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
               prefix.c_str(), learner->port(), actors, config.distributed().envs_per_actor(),
               EnumSpelling(config.distributed().mode()).c_str(), run_dir.c_str());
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

LocalRunOptions LocalRunFlags(const std::string& run_dir, int actors) {
  LocalRunOptions options;
  options.run_dir = run_dir;
  options.actors = actors;
  options.torch_threads = absl::GetFlag(FLAGS_torch_threads);
  options.metrics_address = absl::GetFlag(FLAGS_metrics_address);
  return options;
}

}  // namespace crowdrl::cli
