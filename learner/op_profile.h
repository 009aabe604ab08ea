// Where a PPO update's time goes: LibTorch's (legacy, CPU) profiler around a
// function, its events folded into one row per op or scope name with calls,
// total and self time (total minus the time of the ops it called), so
// dispatch-bound small ops and arithmetic-bound products can be told apart.
// Scopes are RECORD_FUNCTION names (PpoLearner::Update and the network mark
// "ppo.*" and "net.*"). For `crowdrl bench learner --profile`; never on the
// training path.
#ifndef CROWDRL_LEARNER_OP_PROFILE_H_
#define CROWDRL_LEARNER_OP_PROFILE_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace crowdrl::learner {

struct OpTime {
  std::string name;
  int64_t calls = 0;
  double total_us = 0.0;  // inclusive
  double self_us = 0.0;   // exclusive of nested ops
  double flops = 0.0;     // LibTorch's count (matrix products), 0 for others
};

struct OpProfile {
  std::vector<OpTime> ops;  // by self time, largest first
  double wall_us = 0.0;     // of fn, profiler overhead included
  int64_t events = 0;       // ops recorded
};

// Runs fn twice: once timed (plain CPU events), once counting FLOPs (with
// input shapes, slower); the counts per call are carried over to the timed
// rows. fn must do the same work both times (a PPO update on one batch).
OpProfile ProfileOps(const std::function<void()>& fn);

// Single-precision GEMM rate of one [m, k] x [k, n] product on this thread
// (torch::mm, repeated for about `seconds`), in FLOP/s (2 m n k per product).
double GemmFlops(int64_t m, int64_t k, int64_t n, double seconds = 0.2);

}  // namespace crowdrl::learner

#endif  // CROWDRL_LEARNER_OP_PROFILE_H_
