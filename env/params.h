// Passive parameter structs of the simulator and the rewards. They mirror
// proto/crowdrl/v1/config.proto (common/ converts and validates); env/ stays
// free of protobuf so it can be reused on its own. Defaults are CrowdNav++'s
// (holonomic robot, circle crossing) and the paper's, units in the comments.
#ifndef CROWDRL_ENV_PARAMS_H_
#define CROWDRL_ENV_PARAMS_H_

#include <cmath>
#include <string>

namespace crowdrl::env {

enum class Predictor { kNone, kConstVel, kTruth, kGst };
enum class RewardKind { kCrowdNav, kTgrf, kAdaptive };
enum class AdaptivePredMode { kEquation, kCrowdNav };

struct RobotParams {
  double radius = 0.3;        // m
  double v_pref = 1.0;        // m/s
  double sensor_range = 5.0;  // m, surface distance
};

struct HumanParams {
  double radius = 0.3;  // m (attributes not randomized)
  double v_pref = 1.0;  // m/s
  double radius_min = 0.3, radius_max = 0.5;    // m
  double v_pref_min = 0.5, v_pref_max = 1.5;    // m/s
  double neighbor_dist = 10.0;                  // m
  double neighbor_dist_min = 5.0, neighbor_dist_max = 10.0;  // m
  double time_horizon = 5.0;      // s
  double safety_space = 0.15;     // m
  double others_max_speed = 1.0;  // m/s
};

struct EnvParams {
  double time_step = 0.25;   // s
  double time_limit = 50.0;  // s
  int human_num = 20;
  bool randomize_attributes = true;
  bool random_goal_changing = true;
  bool end_goal_changing = true;
  double goal_change_period = 5.0;  // s
  double goal_change_chance = 0.5;
  Predictor predictor = Predictor::kConstVel;
  int predict_steps = 5;
  // kGst: the trained model (env/trajectory_predictor.h); its history length
  // replaces history_steps.
  std::string predictor_model;
  int history_steps = 8;  // observed frames kept per human (CrowdEnv::history())
  double arena_size = 6.0;            // m
  double min_start_goal_dist = 8.0;   // m
  double circle_radius = 6.0 * std::sqrt(2.0);  // m
  double spawn_noise = 2.0;           // m
  double discomfort_dist = 0.25;      // m, spawn clearance
  double goal_tolerance = 0.3;        // m
  bool crowdnav_quirks = true;
  bool intrusion_metrics = false;
  RobotParams robot;
  HumanParams humans;
};

struct CrowdNavRewardParams {
  double collision_penalty = -20.0;
  double danger_dist = 0.25;           // m
  double danger_penalty_factor = 10.0;  // per m per s
  double potential_factor = 2.0;       // per m
  double pred_penalty = -20.0;
};

struct TgrfRewardParams {
  double collision_penalty = -10.0;
  double intensity = 0.25;
  double mu = 0.0;      // m
  double sigma = 0.2;   // m
  double zone = 0.5;    // m
  double potential_factor = 1.5;
  double pred_penalty = -10.0;
};

struct AdaptiveRewardParams {
  double sigma = 8.0;        // m
  double decay_rate = 0.1;   // per m (lambda)
  double collision_scale = -10.0;
  double disc_weight = 0.5;
  double zone = 0.25;        // m
  double potential_factor = 2.0;
  AdaptivePredMode pred_mode = AdaptivePredMode::kEquation;
  double crowdnav_pred_penalty = -20.0;
  double collision_floor = 0.0;  // < 0 caps r_col from above; 0 = off
};

struct RewardParams {
  RewardKind kind = RewardKind::kCrowdNav;
  double success_reward = 10.0;
  double timeout_reward = 0.0;
  double pred_radius = 0.6;  // m, centre distance of a predicted intrusion
  CrowdNavRewardParams crowdnav;
  TgrfRewardParams tgrf;
  AdaptiveRewardParams adaptive;
};

}  // namespace crowdrl::env

#endif  // CROWDRL_ENV_PARAMS_H_
