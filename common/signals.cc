#include "common/signals.h"

#include <csignal>
#include <cstdlib>
#include <unistd.h>

#include <atomic>

namespace crowdrl {
namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};

void OnStopSignal(int sig) {
  // A second SIGINT / SIGTERM while stopping exits at once; SIGHUP (a dead
  // parent, which the kernel may report more than once) never does.
  if (g_stop.exchange(true)) {
    if (sig != SIGHUP) _exit(128 + sig);
    return;
  }
  g_signal.store(sig);
}

}  // namespace

void InstallStopSignalHandlers() {
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGHUP, &action, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

bool StopRequested() { return g_stop.load(); }
int StopSignal() { return g_signal.load(); }
void RequestStop() { g_stop.store(true); }

}  // namespace crowdrl
