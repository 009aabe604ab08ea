#include "cli/process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "common/signals.h"
#include "common/status_macros.h"

namespace crowdrl::cli {

std::string SelfExe() {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("crowdrl") : p.string();
}

std::string Thousands(int64_t v) {
  std::string digits = absl::StrCat(v < 0 ? -v : v);
  std::string out;
  for (size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) out.push_back(',');
    out.push_back(digits[i]);
  }
  return v < 0 ? "-" + out : out;
}

std::string Duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  if (s < 120) return absl::StrFormat("%.0f s", s);
  if (s < 7200) return absl::StrFormat("%.0f min", s / 60);
  return absl::StrFormat("%.1f h", s / 3600);
}

absl::StatusOr<pid_t> StartChild(const std::vector<std::string>& args,
                                 const ChildOptions& options) {
  if (args.empty()) return absl::InvalidArgumentError("StartChild: no command");
  // Everything the child needs is prepared before fork: after it only
  // async-signal-safe calls are made.
  std::vector<std::string> copy = args;
  std::vector<char*> argv;
  for (std::string& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  int log_fd = -1;
  if (!options.log_path.empty()) {
    log_fd = open(options.log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (log_fd < 0) {
      return absl::InternalError(
          absl::StrCat("cannot open ", options.log_path, ": ", std::strerror(errno)));
    }
  }
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    const int err = errno;
    if (log_fd >= 0) close(log_fd);
    return absl::InternalError(absl::StrCat("fork failed: ", std::strerror(err)));
  }
  if (pid == 0) {
    if (options.term_with_parent) {
      prctl(PR_SET_PDEATHSIG, SIGHUP);
      if (getppid() != parent) _exit(127);  // the parent died before prctl
    }
    if (log_fd >= 0) {
      dup2(log_fd, 1);
      dup2(log_fd, 2);
    }
    // The parent may block SIGINT/SIGTERM in other threads; start clean.
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  if (log_fd >= 0) close(log_fd);
  return pid;
}

std::string DescribeExit(int wait_status) {
  return WIFSIGNALED(wait_status) ? absl::StrCat("was killed by signal ", WTERMSIG(wait_status))
                                  : absl::StrCat("exited with code ", WEXITSTATUS(wait_status));
}

absl::Status RunChild(const std::vector<std::string>& args, const ChildOptions& options) {
  CROWDRL_ASSIGN_OR_RETURN(const pid_t pid, StartChild(args, options));
  bool stop_sent = false;
  int status = 0;
  while (true) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (r < 0 && errno != EINTR) {
      return absl::InternalError(absl::StrCat("waitpid failed: ", std::strerror(errno)));
    }
    if (options.forward_stop && !stop_sent && StopRequested()) {
      kill(pid, SIGTERM);
      stop_sent = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return absl::OkStatus();
  const std::string how = DescribeExit(status);
  return absl::InternalError(absl::StrCat("`", args[0], " ", args.size() > 1 ? args[1] : "", "` ",
                                          how,
                                          options.log_path.empty()
                                              ? ""
                                              : absl::StrCat(" (log: ", options.log_path, ")")));
}

}  // namespace crowdrl::cli
