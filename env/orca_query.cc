#include "env/orca_query.h"


namespace crowdrl::env {

std::vector<Eigen::Vector2d> EgoOrcaVelocities(
    const std::vector<OrcaAgentSpec>& agents, const HumanParams& humans,
    double time_step) {
  const int n = static_cast<int>(agents.size());
  std::vector<Eigen::Vector2d> out;
  out.reserve(n);
  std::vector<OrcaNeighbor> others;
  OrcaSolver solver;
  for (int j = 0; j < n; ++j) {
    const OrcaAgentSpec& ego = agents[j];
    others.clear();
    for (int i = 0; i < n; ++i) {
      if (i == j) continue;
      others.push_back({ToVec2f(agents[i].position), ToVec2f(agents[i].velocity),
                        OrcaRadius(agents[i].radius, humans.safety_space)});
    }
    OrcaQuery q;
    q.position = ToVec2f(ego.position);
    q.velocity = ToVec2f(ego.velocity);
    q.pref_velocity = ToVec2f(OrcaPreferredVelocity(ego.position, ego.goal));
    q.radius = OrcaRadius(ego.radius, humans.safety_space);
    q.max_speed = static_cast<float>(ego.v_pref);
    q.neighbor_dist = static_cast<float>(ego.neighbor_dist);
    q.time_horizon = static_cast<float>(humans.time_horizon);
    q.time_step = static_cast<float>(time_step);
    const Vec2f v = solver.ComputeVelocity(q, others.data(),
                                           static_cast<int>(others.size()));
    out.emplace_back(v.x, v.y);
  }
  return out;
}

}  // namespace crowdrl::env
