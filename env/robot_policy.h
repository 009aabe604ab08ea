// Scripted robot policies for baselines and tests:
//   zero - stand still;
//   goal - straight to the goal at v_pref;
//   orca - CrowdNav++'s ORCA robot (reference doc section 9): the ego-only
//          ORCA query (radius + 0.16, unit preferred velocity, v_pref) against
//          the robot's belief of the crowd (CrowdEnv::belief()). With the
//          CrowdNav++ quirks its solver, like the humans', is built at first
//          use and keeps the neighbour distance and radii of that moment.
#ifndef CROWDRL_ENV_ROBOT_POLICY_H_
#define CROWDRL_ENV_ROBOT_POLICY_H_

#include <memory>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "env/crowd_env.h"
#include "env/orca.h"

namespace crowdrl::env {

class RobotPolicy {
 public:
  virtual ~RobotPolicy() = default;
  // Called after every env.Reset(), before the first Act().
  virtual void Reset(const CrowdEnv& env) { (void)env; }
  // The desired robot velocity (m/s) for the env's current state.
  virtual Eigen::Vector2d Act(const CrowdEnv& env) = 0;
};

class ZeroPolicy final : public RobotPolicy {
 public:
  Eigen::Vector2d Act(const CrowdEnv& env) override;
};

class GoalPolicy final : public RobotPolicy {
 public:
  Eigen::Vector2d Act(const CrowdEnv& env) override;
};

class OrcaRobotPolicy final : public RobotPolicy {
 public:
  void Reset(const CrowdEnv& env) override;
  Eigen::Vector2d Act(const CrowdEnv& env) override;

 private:
  bool built_ = false;
  float neighbor_dist_ = 0.0f;
  std::vector<float> radii_;
  std::vector<OrcaNeighbor> others_;
  OrcaSolver solver_;
};

// The names MakeRobotPolicy accepts, for help and error messages.
const std::vector<std::string>& RobotPolicyNames();
absl::StatusOr<std::unique_ptr<RobotPolicy>> MakeRobotPolicy(
    absl::string_view name);

}  // namespace crowdrl::env

#endif  // CROWDRL_ENV_ROBOT_POLICY_H_
