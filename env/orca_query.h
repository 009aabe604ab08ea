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
#include "env/params.h"

namespace crowdrl::env {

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
