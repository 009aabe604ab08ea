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
  // On the thread's alternate signal stack where it has one: oneDNN's GEMM
  // points the stack pointer into the heap while it runs (policy/matmul.cc).
  action.sa_flags = SA_ONSTACK;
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
