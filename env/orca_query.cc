#include "env/orca_query.h"

#include "env/orca.h"

namespace crowdrl::env {

std::vector<Eigen::Vector2d> EgoOrcaVelocities(
    const std::vector<OrcaAgentSpec>& agents, const HumanParams& humans,
    double time_step) {
  auto to_float = [](const Eigen::Vector2d& v) {
    return Vec2f{static_cast<float>(v.x()), static_cast<float>(v.y())};
  };
  auto orca_radius = [&](double r) {
    return static_cast<float>(r + 0.01 + humans.safety_space);
  };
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
      others.push_back({to_float(agents[i].position), to_float(agents[i].velocity),
                        orca_radius(agents[i].radius)});
    }
    Eigen::Vector2d pref = ego.goal - ego.position;
    const double speed = pref.norm();
    if (speed > 1.0) pref /= speed;
    OrcaQuery q;
    q.position = to_float(ego.position);
    q.velocity = to_float(ego.velocity);
    q.pref_velocity = to_float(pref);
    q.radius = orca_radius(ego.radius);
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
