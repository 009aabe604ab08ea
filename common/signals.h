// SIGTERM / SIGINT / SIGHUP as a flag that long-running loops poll: the
// learner checkpoints and stops, the actor stops, `crowdrl train` stops its
// children. SIGHUP is also what a child of `crowdrl grid` gets when the grid
// dies (cli/process.h).
#ifndef CROWDRL_COMMON_SIGNALS_H_
#define CROWDRL_COMMON_SIGNALS_H_

namespace crowdrl {

// Installs the handlers (idempotent). A second SIGTERM or SIGINT while
// stopping exits the process at once with 128 + signal; repeated SIGHUPs are
// ignored.
void InstallStopSignalHandlers();
// True once SIGTERM, SIGINT or SIGHUP arrived (or RequestStop() was called).
bool StopRequested();
// The signal that asked to stop (0 when none or RequestStop()).
int StopSignal();
void RequestStop();

}  // namespace crowdrl

#endif  // CROWDRL_COMMON_SIGNALS_H_
