// A learned policy as an env::RobotPolicy, for evaluation: the Gaussian mean
// (deterministic) of the network, with its GRU state carried through the
// episode and reset at every env.Reset().
#ifndef CROWDRL_POLICY_LEARNED_ROBOT_POLICY_H_
#define CROWDRL_POLICY_LEARNED_ROBOT_POLICY_H_

#include <torch/torch.h>

#include "env/robot_policy.h"
#include "policy/networks.h"

namespace crowdrl::policy {

class LearnedRobotPolicy final : public env::RobotPolicy {
 public:
  explicit LearnedRobotPolicy(ActorCritic net);
  void Reset(const env::CrowdEnv& env) override;
  Eigen::Vector2d Act(const env::CrowdEnv& env) override;

 private:
  ActorCritic net_;
  torch::Tensor hidden_;
  bool episode_start_ = true;
};

}  // namespace crowdrl::policy

#endif  // CROWDRL_POLICY_LEARNED_ROBOT_POLICY_H_
