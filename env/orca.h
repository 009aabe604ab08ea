// Optimal Reciprocal Collision Avoidance for one ego agent, as CrowdNav++ uses
// it: every other agent within the neighbour distance contributes an ORCA
// half-plane (nearest first), and the new velocity is the point of the
// permitted region closest to the preferred velocity, found by the
// incremental 2-D linear program with the 1-D sub-problem on each line and,
// when the constraints are infeasible, the 3-D fallback that minimises the
// largest penetration.
//
// Algorithm: J. van den Berg, S. J. Guy, M. Lin, D. Manocha, "Reciprocal
// n-body collision avoidance", Robotics Research (ISRR), 2011, Sections 4-5.
// Written here from the paper. Arithmetic is single precision with
// epsilon 1e-5 and the operation order of the reference RVO2 library, so
// results match it to float rounding (tests/env/orca_test.cc checks this
// against velocities a reference build returned).
#ifndef CROWDRL_ENV_ORCA_H_
#define CROWDRL_ENV_ORCA_H_

#include <cmath>
#include <utility>
#include <vector>

namespace crowdrl::env {

struct Vec2f {
  float x = 0.0f;
  float y = 0.0f;
};

inline Vec2f operator+(Vec2f a, Vec2f b) { return {a.x + b.x, a.y + b.y}; }
inline Vec2f operator-(Vec2f a, Vec2f b) { return {a.x - b.x, a.y - b.y}; }
inline Vec2f operator-(Vec2f a) { return {-a.x, -a.y}; }
inline Vec2f operator*(float s, Vec2f a) { return {s * a.x, s * a.y}; }
// Division multiplies by the reciprocal, as the reference implementation.
inline Vec2f operator/(Vec2f a, float s) {
  const float inv = 1.0f / s;
  return {a.x * inv, a.y * inv};
}
inline float Dot(Vec2f a, Vec2f b) { return a.x * b.x + a.y * b.y; }
inline float Det(Vec2f a, Vec2f b) { return a.x * b.y - a.y * b.x; }
inline float AbsSq(Vec2f a) { return Dot(a, a); }

// Another agent as the ego's solver sees it. radius is the ORCA radius
// (body radius + 0.01 + safety space in CrowdNav++), metres.
struct OrcaNeighbor {
  Vec2f position;  // m
  Vec2f velocity;  // m/s
  float radius;    // m
};

struct OrcaQuery {
  Vec2f position;       // m
  Vec2f velocity;       // m/s, current velocity
  Vec2f pref_velocity;  // m/s
  float radius;         // m, ORCA radius of the ego
  float max_speed;      // m/s, > 0
  float neighbor_dist;  // m; agents at distance >= this are ignored
  float time_horizon;   // s, tau > 0
  float time_step;      // s, simulation step (used inside collisions)
};

// Reusable solver: keeps its scratch buffers between queries so that a query
// does not allocate once warm. Not thread-safe; use one per thread.
class OrcaSolver {
 public:
  // The ego's new velocity (norm <= max_speed). `others` holds every other
  // agent; order only breaks ties between equal distances.
  Vec2f ComputeVelocity(const OrcaQuery& query, const OrcaNeighbor* others,
                        int num_others);

  struct Line {
    Vec2f point;
    Vec2f direction;  // unit vector; permitted side is to the left
  };

 private:
  std::vector<std::pair<float, int>> neighbors_;
  std::vector<Line> lines_;
  std::vector<Line> projected_;
};

}  // namespace crowdrl::env

#endif  // CROWDRL_ENV_ORCA_H_
