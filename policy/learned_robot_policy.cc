#include "policy/learned_robot_policy.h"

#include <mutex>

#include "policy/policy.h"

namespace crowdrl::policy {
namespace {

// Concurrent forward passes from several threads of one process gave
// run-to-run different results here (Debian's serial OpenBLAS keeps shared
// buffers), so inference is serialised across all LearnedRobotPolicy objects;
// env stepping still runs in parallel. docs/policy.md, "Threads".
std::mutex& InferenceMutex() {
  static std::mutex* mu = new std::mutex();
  return *mu;
}

}  // namespace

LearnedRobotPolicy::LearnedRobotPolicy(ActorCritic net) : net_(std::move(net)) {
  net_->eval();
}

void LearnedRobotPolicy::Reset(const env::CrowdEnv& env) {
  (void)env;
  hidden_ = torch::zeros({1, net_->dims().gru_hidden});
  episode_start_ = true;
}

Eigen::Vector2d LearnedRobotPolicy::Act(const env::CrowdEnv& env) {
  const std::vector<float>& o = env.observation();
  // A copy, not a view: LibTorch's own buffers are 64-byte aligned, and BLAS
  // kernels may round differently on differently aligned inputs.
  const torch::Tensor obs =
      torch::from_blob(const_cast<float*>(o.data()), {1, static_cast<int64_t>(o.size())},
                       torch::kFloat32)
          .clone();
  const torch::Tensor starts = torch::full({1}, episode_start_ ? 1.0f : 0.0f);
  std::lock_guard<std::mutex> lock(InferenceMutex());
  const ActResult r = policy::Act(net_, obs, hidden_, starts, /*deterministic=*/true, nullptr);
  hidden_ = r.hidden;
  episode_start_ = false;
  const auto a = r.action.accessor<float, 2>();
  return {a[0][0], a[0][1]};
}

}  // namespace crowdrl::policy
