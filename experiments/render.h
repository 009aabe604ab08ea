// Pictures of the simulator: one episode's trajectories (the paper's Fig. 4:
// robot, humans inside / outside the sensor range, predicted positions) as a
// static or animated SVG, and the risk field C(sigma) over the plane (Figs.
// 2-3) as an SVG with one panel per sigma. Both are self-contained files.
#ifndef CROWDRL_EXPERIMENTS_RENDER_H_
#define CROWDRL_EXPERIMENTS_RENDER_H_

#include <cstdint>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "env/crowd_env.h"
#include "env/robot_policy.h"

namespace crowdrl::experiments {

struct EpisodeFrame {
  double time = 0.0;  // s
  Eigen::Vector2d robot = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> humans;
  std::vector<uint8_t> visible;
  // Predicted positions [human * predict_steps + k - 1] of the observation at
  // this frame (empty for predictor none; hidden humans' entries unused).
  std::vector<Eigen::Vector2d> predictions;
};

struct EpisodeTrace {
  uint32_t seed = 0;
  double time_step = 0.25;
  double robot_radius = 0.3;
  double sensor_range = 5.0;  // surface distance
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();
  std::vector<double> human_radius;
  int predict_steps = 0;  // 0 without predictions
  env::Outcome outcome = env::Outcome::kNothing;
  double episode_return = 0.0;
  std::vector<EpisodeFrame> frames;  // the reset state, then one per step
};

// Runs one episode with `policy` (reset with `seed`) and records it.
EpisodeTrace RecordEpisode(env::CrowdEnv& env, env::RobotPolicy& policy, uint32_t seed);

struct EpisodeSvgOptions {
  bool animate = true;     // SMIL animation at real time; else the whole path
  std::string title;       // shown at the top; empty: seed and outcome
  double pixels_per_m = 28;
};
std::string RenderEpisodeSvg(const EpisodeTrace& trace, const EpisodeSvgOptions& options);

// The crowd the risk field is drawn for.
struct RiskScene {
  std::vector<Eigen::Vector2d> positions;
  std::vector<Eigen::Vector2d> velocities;
  std::vector<double> radii;
  double robot_radius = 0.3;
  double sensor_range = 5.0;
  double half_extent = 8.0;  // the square [-e, e]^2, m
};

// C(sigma) at `point` (paper Eq. 2) for a robot standing there: the sum over
// the humans it would see (surface distance <= sensor range) of speed x
// exp(-d^2 / (2 sigma^2)), with env::RiskField.
double RiskAt(const RiskScene& scene, const Eigen::Vector2d& point, double sigma);

// One panel per sigma, all on one colour scale (0 to the largest value over
// the panels); humans as circles with velocity arrows.
std::string RenderRiskFieldSvg(const RiskScene& scene, const std::vector<double>& sigmas,
                               int resolution = 64);

// A PNG image (8-bit RGB, uncompressed deflate blocks) of width x height
// pixels, rgb row-major: readable by every PNG decoder, no zlib needed.
std::string EncodePng(int width, int height, const std::vector<uint8_t>& rgb);

}  // namespace crowdrl::experiments

#endif  // CROWDRL_EXPERIMENTS_RENDER_H_
