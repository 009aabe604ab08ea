// The ego-only ORCA query of CrowdNav++ for a standalone group of agents:
// every agent of a group computes its velocity against all the others, with
// the ORCA radius r + 0.01 + safety space, max speed v_pref, neighbour
// distance, time horizon and time step of CrowdNav++, and the unit preferred
// velocity towards its goal. This is what `crowdrl sim orca` prints and what
// the reference-vector tests compare.
#ifndef CROWDRL_ENV_ORCA_QUERY_H_
#define CROWDRL_ENV_ORCA_QUERY_H_

#include <vector>

#include "Eigen/Core"
#include "env/orca.h"
#include "env/params.h"

namespace crowdrl::env {

// Helpers of CrowdNav++'s ORCA usage, shared by the humans, the ORCA robot
// and this query.
inline Vec2f ToVec2f(const Eigen::Vector2d& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y())};
}
// Unit vector to the goal when it is more than 1 m away, else the vector
// itself (unit length, not v_pref).
inline Eigen::Vector2d OrcaPreferredVelocity(const Eigen::Vector2d& position,
                                             const Eigen::Vector2d& goal) {
  const Eigen::Vector2d to_goal = goal - position;
  const double speed = to_goal.norm();
  return speed > 1.0 ? Eigen::Vector2d(to_goal / speed) : to_goal;
}
// ORCA radius of a body of radius r (m): r + 0.01 + safety space, computed in
// double and then stored in float, as CrowdNav++ passes it to RVO2.
inline float OrcaRadius(double radius, double safety_space) {
  return static_cast<float>(radius + 0.01 + safety_space);
}

struct OrcaAgentSpec {
  double neighbor_dist = 10.0;  // m
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // m
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  // m/s
  double radius = 0.3;  // m, body radius
  double v_pref = 1.0;  // m/s
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();  // m
};

// New velocity of every agent (m/s), in input order.
std::vector<Eigen::Vector2d> EgoOrcaVelocities(
    const std::vector<OrcaAgentSpec>& agents, const HumanParams& humans,
    double time_step);

}  // namespace crowdrl::env

#endif  // CROWDRL_ENV_ORCA_QUERY_H_
