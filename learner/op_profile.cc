#include "learner/op_profile.h"

#include <torch/csrc/autograd/profiler_legacy.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <map>

namespace crowdrl::learner {

namespace prof = torch::autograd::profiler;

namespace {

OpProfile ProfileOnce(const std::function<void()>& fn, bool count_flops) {
  // Counting FLOPs needs the input shapes, which costs time per op: the
  // timing pass runs without them.
  prof::enableProfilerLegacy(torch::profiler::impl::ProfilerConfig(
      torch::profiler::impl::ProfilerState::CPU,
      /*report_input_shapes=*/count_flops,
      /*profile_memory=*/false, /*with_stack=*/false,
      /*with_flops=*/count_flops));
  const auto start = std::chrono::steady_clock::now();
  fn();
  OpProfile out;
  out.wall_us = std::chrono::duration<double, std::micro>(
                    std::chrono::steady_clock::now() - start)
                    .count();
  prof::thread_event_lists lists = prof::disableProfilerLegacy();
  std::map<std::string, OpTime> by_name;
  for (std::vector<prof::LegacyEvent>& events : lists) {
    // Ranges nest per thread: a stack of open pushes with their children's
    // time.
    struct Open {
      prof::LegacyEvent* push;
      double child_us;
    };
    std::vector<Open> stack;
    for (prof::LegacyEvent& e : events) {
      if (e.kindStr() == "push") {
        stack.push_back({&e, 0.0});
      } else if (e.kindStr() == "pop" && !stack.empty()) {
        // A pop closes the open push with its handle (normally the top).
        auto it = std::find_if(
            stack.rbegin(), stack.rend(),
            [&](const Open& o) { return o.push->handle() == e.handle(); });
        if (it == stack.rend()) continue;
        const Open open = *it;
        stack.erase(std::next(it).base(), stack.end());
        const double total = open.push->cpuElapsedUs(e);
        OpTime& t = by_name[open.push->name()];
        t.name = open.push->name();
        t.calls += 1;
        t.total_us += total;
        t.self_us += total - open.child_us;
        t.flops += static_cast<double>(open.push->flops());
        out.events += 1;
        if (!stack.empty()) stack.back().child_us += total;
      }
    }
  }
  for (auto& [name, t] : by_name) out.ops.push_back(std::move(t));
  return out;
}

}  // namespace

OpProfile ProfileOps(const std::function<void()>& fn) {
  OpProfile timed = ProfileOnce(fn, /*count_flops=*/false);
  const OpProfile counted = ProfileOnce(fn, /*count_flops=*/true);
  std::map<std::string, double> flops;
  for (const OpTime& op : counted.ops) flops[op.name] = op.flops / op.calls;
  for (OpTime& op : timed.ops) {
    if (auto it = flops.find(op.name); it != flops.end())
      op.flops = it->second * op.calls;
  }
  std::sort(
      timed.ops.begin(), timed.ops.end(),
      [](const OpTime& a, const OpTime& b) { return a.self_us > b.self_us; });
  return timed;
}

double GemmFlops(int64_t m, int64_t k, int64_t n, double seconds) {
  torch::NoGradGuard no_grad;
  const torch::Tensor a = torch::randn({m, k});
  const torch::Tensor b = torch::randn({k, n});
  torch::Tensor c = torch::mm(a, b);  // warm-up
  int64_t reps = 0;
  const auto start = std::chrono::steady_clock::now();
  double elapsed = 0.0;
  while (reps < 5 || elapsed < seconds) {
    torch::mm_out(c, a, b);
    ++reps;
    elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
  }
  return 2.0 * m * n * k * reps / elapsed;
}

}  // namespace crowdrl::learner
