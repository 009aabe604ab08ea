// SIGTERM / SIGINT as a flag that long-running loops poll: the learner
// checkpoints and stops, the actor stops, `crowdrl train` stops its children.
#ifndef CROWDRL_COMMON_SIGNALS_H_
#define CROWDRL_COMMON_SIGNALS_H_

namespace crowdrl {

// Installs the handlers (idempotent). A second signal while stopping exits
// the process at once with 128 + signal.
void InstallStopSignalHandlers();
// True once SIGTERM or SIGINT arrived (or RequestStop() was called).
bool StopRequested();
// The signal that asked to stop (0 when none or RequestStop()).
int StopSignal();
void RequestStop();

}  // namespace crowdrl

#endif  // CROWDRL_COMMON_SIGNALS_H_
