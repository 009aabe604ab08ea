// Helpers of the commands that start other crowdrl processes (train's actors
// and eval, grid's cells): the binary's own path, starting a child and
// running one to completion, and human-readable numbers for progress lines.
#ifndef CROWDRL_CLI_PROCESS_H_
#define CROWDRL_CLI_PROCESS_H_

#include <sys/types.h>

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace crowdrl::cli {

// This binary (/proc/self/exe), or "crowdrl" if that cannot be read.
std::string SelfExe();

// "12,480".
std::string Thousands(int64_t v);
// "40 s", "12 min", "1.5 h".
std::string Duration(double seconds);

struct ChildOptions {
  // Standard output and error go here (appended); empty: inherited.
  std::string log_path;
  // The child gets SIGHUP when its parent dies (PR_SET_PDEATHSIG), so a
  // killed parent does not leave it running; crowdrl stops cleanly on it
  // (common/signals.h). The kernel sends it again for each thread of the
  // parent the child is reparented to, hence SIGHUP, which never escalates.
  bool term_with_parent = true;
  // RunChild only: while waiting, if StopRequested() (common/signals.h), the
  // child is sent SIGTERM once and then waited for.
  bool forward_stop = true;
};

// Starts args[0] (a path; no PATH lookup) with args; the child's pid, for the
// caller to wait for.
absl::StatusOr<pid_t> StartChild(const std::vector<std::string>& args, const ChildOptions& options);

// How a child ended, from its waitpid status: "exited with code 3", "was
// killed by signal 9".
std::string DescribeExit(int wait_status);

// StartChild, then waits for it. OK when it exits with code 0; otherwise an
// error naming the command and how it ended.
absl::Status RunChild(const std::vector<std::string>& args, const ChildOptions& options);

}  // namespace crowdrl::cli

#endif  // CROWDRL_CLI_PROCESS_H_
