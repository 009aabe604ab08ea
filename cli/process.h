// Helpers of the commands that start other crowdrl processes (train's actors
// and eval, grid's cells): the binary's own path, running a child to
// completion, and human-readable numbers for progress lines.
#ifndef CROWDRL_CLI_PROCESS_H_
#define CROWDRL_CLI_PROCESS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"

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
  // While waiting, if StopRequested() (common/signals.h), the child is sent
  // SIGTERM once and then waited for.
  bool forward_stop = true;
};

// Runs args[0] with args and waits for it. OK when it exits with code 0;
// otherwise an error naming the command and how it ended.
absl::Status RunChild(const std::vector<std::string>& args, const ChildOptions& options);

}  // namespace crowdrl::cli

#endif  // CROWDRL_CLI_PROCESS_H_
