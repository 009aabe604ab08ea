#include "env/robot_policy.h"

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "env/orca_query.h"

namespace crowdrl::env {

Eigen::Vector2d ZeroPolicy::Act(const CrowdEnv& env) {
  (void)env;
  return Eigen::Vector2d::Zero();
}

Eigen::Vector2d GoalPolicy::Act(const CrowdEnv& env) {
  const AgentState& robot = env.robot();
  const Eigen::Vector2d to_goal = robot.goal - robot.position;
  const double dist = to_goal.norm();
  if (dist == 0.0) return Eigen::Vector2d::Zero();
  // Do not overshoot: within one step of the goal, land on it.
  const double speed = std::min(robot.v_pref, dist / env.params().time_step);
  return to_goal / dist * speed;
}

void OrcaRobotPolicy::Reset(const CrowdEnv& env) {
  (void)env;
  built_ = false;
}

Eigen::Vector2d OrcaRobotPolicy::Act(const CrowdEnv& env) {
  const EnvParams& p = env.params();
  const std::vector<BeliefState>& belief = env.belief();
  const int n = static_cast<int>(belief.size());
  if (!built_ || !p.crowdnav_quirks) {
    built_ = true;
    neighbor_dist_ = static_cast<float>(
        p.crowdnav_quirks ? env.shared_neighbor_dist() : p.humans.neighbor_dist);
    radii_.resize(n);
    for (int i = 0; i < n; ++i) radii_[i] = env.OrcaRadius(belief[i].radius);
  }
  others_.resize(n);
  for (int i = 0; i < n; ++i) {
    others_[i] = {ToVec2f(belief[i].position), ToVec2f(belief[i].velocity),
                  radii_[i]};
  }
  const AgentState& robot = env.robot();
  OrcaQuery q;
  q.position = ToVec2f(robot.position);
  q.velocity = ToVec2f(robot.velocity);
  q.pref_velocity = ToVec2f(OrcaPreferredVelocity(robot.position, robot.goal));
  q.radius = env.OrcaRadius(robot.radius);
  q.max_speed = static_cast<float>(robot.v_pref);
  q.neighbor_dist = neighbor_dist_;
  q.time_horizon = static_cast<float>(p.humans.time_horizon);
  q.time_step = static_cast<float>(p.time_step);
  const Vec2f v = solver_.ComputeVelocity(q, others_.data(), n);
  return {static_cast<double>(v.x), static_cast<double>(v.y)};
}

const std::vector<std::string>& RobotPolicyNames() {
  static const auto* names = new std::vector<std::string>{"zero", "goal", "orca"};
  return *names;
}

absl::StatusOr<std::unique_ptr<RobotPolicy>> MakeRobotPolicy(
    absl::string_view name) {
  if (name == "zero") return std::make_unique<ZeroPolicy>();
  if (name == "goal") return std::make_unique<GoalPolicy>();
  if (name == "orca") return std::make_unique<OrcaRobotPolicy>();
  return absl::InvalidArgumentError(
      absl::StrCat("robot_policy must be one of ",
                   absl::StrJoin(RobotPolicyNames(), ", "), ", got \"", name,
                   "\""));
}

}  // namespace crowdrl::env
