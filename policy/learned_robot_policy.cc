#include "policy/learned_robot_policy.h"

#include "policy/policy.h"

namespace crowdrl::policy {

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
  // Several of these may run at once on one network (evaluation workers):
  // inference only reads it, and policy/blas_guard.h keeps the products apart.
  const ActResult r = policy::Act(net_, obs, hidden_, starts, /*deterministic=*/true, nullptr);
  hidden_ = r.hidden;
  episode_start_ = false;
  const auto a = r.action.accessor<float, 2>();
  return {a[0][0], a[0][1]};
}

}  // namespace crowdrl::policy
