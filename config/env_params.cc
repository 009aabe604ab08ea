#include "config/env_params.h"

namespace crowdrl {

namespace {

env::Predictor ToEnvPredictor(v1::EnvConfig::Predictor p) {
  switch (p) {
    case v1::EnvConfig::NONE:
      return env::Predictor::kNone;
    case v1::EnvConfig::TRUTH:
      return env::Predictor::kTruth;
    case v1::EnvConfig::GST:
      return env::Predictor::kGst;
    default:  // CONST_VEL; validation rejects the rest
      return env::Predictor::kConstVel;
  }
}

}  // namespace

env::EnvParams ToEnvParams(const v1::EnvConfig& c) {
  env::EnvParams p;
  p.time_step = c.time_step();
  p.time_limit = c.time_limit();
  p.human_num = c.human_num();
  p.randomize_attributes = c.randomize_attributes();
  p.random_goal_changing = c.random_goal_changing();
  p.end_goal_changing = c.end_goal_changing();
  p.goal_change_period = c.goal_change_period();
  p.goal_change_chance = c.goal_change_chance();
  p.predictor = ToEnvPredictor(c.predictor());
  p.predict_steps = c.predict_steps();
  p.predictor_model = c.predictor_model();
  p.arena_size = c.arena_size();
  p.min_start_goal_dist = c.min_start_goal_dist();
  p.circle_radius = c.circle_radius();
  p.spawn_noise = c.spawn_noise();
  p.discomfort_dist = c.discomfort_dist();
  p.goal_tolerance = c.goal_tolerance();
  p.crowdnav_quirks = c.crowdnav_quirks();
  p.intrusion_metrics = c.intrusion_metrics();
  p.robot.radius = c.robot().radius();
  p.robot.v_pref = c.robot().v_pref();
  p.robot.sensor_range = c.robot().sensor_range();
  const v1::HumanConfig& h = c.humans();
  p.humans.radius = h.radius();
  p.humans.v_pref = h.v_pref();
  p.humans.radius_min = h.radius_min();
  p.humans.radius_max = h.radius_max();
  p.humans.v_pref_min = h.v_pref_min();
  p.humans.v_pref_max = h.v_pref_max();
  p.humans.neighbor_dist = h.neighbor_dist();
  p.humans.neighbor_dist_min = h.neighbor_dist_min();
  p.humans.neighbor_dist_max = h.neighbor_dist_max();
  p.humans.time_horizon = h.time_horizon();
  p.humans.safety_space = h.safety_space();
  p.humans.others_max_speed = h.others_max_speed();
  return p;
}

env::RewardParams ToRewardParams(const v1::RewardConfig& c) {
  env::RewardParams p;
  switch (c.kind()) {
    case v1::RewardConfig::TGRF:
      p.kind = env::RewardKind::kTgrf;
      break;
    case v1::RewardConfig::ADAPTIVE:
      p.kind = env::RewardKind::kAdaptive;
      break;
    default:  // CROWDNAV; validation rejects the rest
      p.kind = env::RewardKind::kCrowdNav;
      break;
  }
  p.success_reward = c.success_reward();
  p.timeout_reward = c.timeout_reward();
  p.pred_radius = c.pred_radius();
  p.crowdnav.collision_penalty = c.crowdnav().collision_penalty();
  p.crowdnav.danger_dist = c.crowdnav().danger_dist();
  p.crowdnav.danger_penalty_factor = c.crowdnav().danger_penalty_factor();
  p.crowdnav.potential_factor = c.crowdnav().potential_factor();
  p.crowdnav.pred_penalty = c.crowdnav().pred_penalty();
  p.tgrf.collision_penalty = c.tgrf().collision_penalty();
  p.tgrf.intensity = c.tgrf().intensity();
  p.tgrf.mu = c.tgrf().mu();
  p.tgrf.sigma = c.tgrf().sigma();
  p.tgrf.zone = c.tgrf().zone();
  p.tgrf.potential_factor = c.tgrf().potential_factor();
  p.tgrf.pred_penalty = c.tgrf().pred_penalty();
  const v1::AdaptiveReward& a = c.adaptive();
  p.adaptive.sigma = a.sigma();
  p.adaptive.decay_rate = a.decay_rate();
  p.adaptive.collision_scale = a.collision_scale();
  p.adaptive.disc_weight = a.disc_weight();
  p.adaptive.zone = a.zone();
  p.adaptive.potential_factor = a.potential_factor();
  p.adaptive.pred_mode = a.pred_mode() == v1::AdaptiveReward::CROWDNAV
                             ? env::AdaptivePredMode::kCrowdNav
                             : env::AdaptivePredMode::kEquation;
  p.adaptive.crowdnav_pred_penalty = a.crowdnav_pred_penalty();
  p.adaptive.collision_floor = a.collision_floor();
  return p;
}

}  // namespace crowdrl
