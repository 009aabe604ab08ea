#include "env/crowd_env.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "env/check.h"
#include "env/orca_query.h"

namespace crowdrl::env {
namespace {

// CrowdNav++ redraws without bound; a crowd that cannot be placed is a
// configuration error, reported instead of hanging.
constexpr int kMaxPlacementTries = 1000000;

}  // namespace

CrowdEnv::CrowdEnv(const EnvParams& params, const RewardParams& reward)
    : params_(params), reward_(reward) {
  CROWDRL_CHECK(params_.human_num >= 0, "human_num must be >= 0");
  CROWDRL_CHECK(params_.time_step > 0, "time_step must be > 0");
  goal_change_steps_ = std::max(
      1, static_cast<int>(
             std::lround(params_.goal_change_period / params_.time_step)));
  observation_.assign(ObservationSize(params_), 0.0f);
  history_steps_ = params_.history_steps;
  if (params_.predictor == Predictor::kGst) {
    absl::StatusOr<TrajectoryPredictorPtr> model = PredictorFor(params_);
    CROWDRL_CHECK(model.ok(), std::string(model.status().message()).c_str());
    predictor_ = *std::move(model);
    history_steps_ = predictor_->history_steps();
    predict_scratch_.assign(static_cast<size_t>(params_.human_num) * params_.predict_steps * 2,
                            0.0f);
  }
  CROWDRL_CHECK(history_steps_ >= 1, "history_steps must be >= 1");
}

float CrowdEnv::OrcaRadius(double radius) const {
  return env::OrcaRadius(radius, params_.humans.safety_space);
}

void CrowdEnv::GenerateRobot() {
  const double a = params_.arena_size;
  double px, py, gx, gy;
  do {
    px = rng_.Uniform(-a, a);
    py = rng_.Uniform(-a, a);
    gx = rng_.Uniform(-a, a);
    gy = rng_.Uniform(-a, a);
  } while (std::hypot(px - gx, py - gy) < params_.min_start_goal_dist);
  robot_ = AgentState{};
  robot_.position = {px, py};
  robot_.goal = {gx, gy};
  robot_.radius = params_.robot.radius;
  robot_.v_pref = params_.robot.v_pref;
}

bool CrowdEnv::IsClear(const Eigen::Vector2d& point, double radius,
                       int skip) const {
  auto clear_of = [&](const AgentState& agent) {
    const double min_dist = radius + agent.radius + params_.discomfort_dist;
    return !((point - agent.position).norm() < min_dist ||
             (point - agent.goal).norm() < min_dist);
  };
  if (!clear_of(robot_)) return false;
  for (int i = 0; i < static_cast<int>(humans_.size()); ++i) {
    if (i != skip && !clear_of(humans_[i])) return false;
  }
  return true;
}

AgentState CrowdEnv::SpawnHuman(int index) {
  const HumanParams& hp = params_.humans;
  AgentState human;
  double neighbor_dist = hp.neighbor_dist;
  if (params_.randomize_attributes) {
    // Agent constructor first (neighbour distance), then
    // sample_random_attributes (v_pref, radius).
    neighbor_dist = rng_.Uniform(hp.neighbor_dist_min, hp.neighbor_dist_max);
    shared_neighbor_dist_ = neighbor_dist;
    human.v_pref = rng_.Uniform(hp.v_pref_min, hp.v_pref_max);
    human.radius = rng_.Uniform(hp.radius_min, hp.radius_max);
  } else {
    human.v_pref = hp.v_pref;
    human.radius = hp.radius;
  }
  const double two_pi = 2.0 * M_PI;
  Eigen::Vector2d p;
  int tries = 0;
  while (true) {
    const double angle = rng_.Random() * two_pi;
    const double noise_x = rng_.Uniform(0.0, 1.0) * params_.spawn_noise;
    const double noise_y = rng_.Uniform(0.0, 1.0) * params_.spawn_noise;
    p = {params_.circle_radius * std::cos(angle) + noise_x,
         params_.circle_radius * std::sin(angle) + noise_y};
    if (IsClear(p, human.radius, /*skip=*/-1)) break;
    CROWDRL_CHECK(++tries < kMaxPlacementTries,
                  "cannot place a human: crowd too dense for env.circle_radius");
  }
  human.position = p;
  human.goal = -p;
  if (index < static_cast<int>(drawn_neighbor_dist_.size())) {
    drawn_neighbor_dist_[index] = neighbor_dist;
    solvers_[index] = HumanSolver{};
  } else {
    drawn_neighbor_dist_.push_back(neighbor_dist);
    solvers_.emplace_back();
  }
  return human;
}

void CrowdEnv::Reset(uint32_t seed) {
  seed_ = seed;
  rng_.Seed(seed);
  time_ = 0.0;
  step_count_ = 0;
  done_ = false;
  humans_.clear();
  drawn_neighbor_dist_.clear();
  solvers_.clear();
  shared_neighbor_dist_ = params_.humans.neighbor_dist;

  GenerateRobot();
  // CrowdNav++ draws the human count with randint(n, n + 1): no draw.
  rng_.RandInt(params_.human_num, params_.human_num + 1);
  for (int i = 0; i < params_.human_num; ++i) {
    const AgentState human = SpawnHuman(i);
    humans_.push_back(human);
  }

  const int h = params_.human_num;
  belief_.assign(h, BeliefState{});  // zeros, as CrowdNav++ before reset
  visible_.assign(h, 0);
  const int k = params_.predict_steps;
  predictions_.assign(params_.predictor == Predictor::kNone ? 0 : h * k,
                      Eigen::Vector2d::Zero());
  truth_future_.assign(h * k, Eigen::Vector2d::Zero());
  history_pos_.assign(static_cast<size_t>(history_steps_) * h * 2, 0.0f);
  history_valid_.assign(static_cast<size_t>(history_steps_) * h, 0);
  track_broken_.assign(h, 0);
  tracks_.assign(h, 0);
  awaiting_predictions_ = false;
  potential_ = (robot_.goal - robot_.position).norm();

  episode_ = EpisodeSummary{};
  episode_.seed = seed;
  BuildObservation(/*reset=*/true);
}

void CrowdEnv::EnsureSolver(int j) {
  HumanSolver& solver = solvers_[j];
  if (solver.built && params_.crowdnav_quirks) return;
  solver.built = true;
  solver.neighbor_dist = static_cast<float>(
      params_.crowdnav_quirks ? shared_neighbor_dist_ : drawn_neighbor_dist_[j]);
  solver.radii.resize(humans_.size());
  for (size_t i = 0; i < humans_.size(); ++i) {
    solver.radii[i] = OrcaRadius(humans_[i].radius);
  }
}

Eigen::Vector2d CrowdEnv::HumanOrcaVelocity(int j,
                                            const Eigen::Vector2d* positions,
                                            const Eigen::Vector2d* velocities) {
  const HumanSolver& solver = solvers_[j];
  const AgentState& ego = humans_[j];
  const int n = static_cast<int>(humans_.size());
  neighbor_scratch_.clear();
  for (int i = 0; i < n; ++i) {
    if (i == j) continue;
    neighbor_scratch_.push_back(
        {ToVec2f(positions[i]), ToVec2f(velocities[i]), solver.radii[i]});
  }
  OrcaQuery q;
  q.position = ToVec2f(positions[j]);
  q.velocity = ToVec2f(velocities[j]);
  q.pref_velocity = ToVec2f(OrcaPreferredVelocity(positions[j], ego.goal));
  q.radius = solver.radii[j];
  q.max_speed = static_cast<float>(ego.v_pref);
  q.neighbor_dist = solver.neighbor_dist;
  q.time_horizon = static_cast<float>(params_.humans.time_horizon);
  q.time_step = static_cast<float>(params_.time_step);
  const Vec2f v = solver_.ComputeVelocity(q, neighbor_scratch_.data(),
                                          static_cast<int>(neighbor_scratch_.size()));
  return {static_cast<double>(v.x), static_cast<double>(v.y)};
}

void CrowdEnv::SnapshotCrowd() {
  const int n = static_cast<int>(humans_.size());
  roll_pos_.resize(n);
  roll_vel_.resize(n);
  roll_next_.resize(n);
  for (int i = 0; i < n; ++i) {
    roll_pos_[i] = humans_[i].position;
    roll_vel_[i] = humans_[i].velocity;
    EnsureSolver(i);
  }
}

void CrowdEnv::ComputeOrcaVelocities() {
  for (int j = 0; j < static_cast<int>(humans_.size()); ++j) {
    roll_next_[j] = HumanOrcaVelocity(j, roll_pos_.data(), roll_vel_.data());
  }
}

void CrowdEnv::RollOutTruth(std::vector<Eigen::Vector2d>* future) {
  const int n = static_cast<int>(humans_.size());
  const int steps = params_.predict_steps;
  SnapshotCrowd();
  for (int k = 0; k < steps; ++k) {
    ComputeOrcaVelocities();
    for (int j = 0; j < n; ++j) {
      roll_vel_[j] = roll_next_[j];
      roll_pos_[j] += roll_next_[j] * params_.time_step;
      (*future)[j * steps + k] = roll_pos_[j];
    }
  }
}

void CrowdEnv::ChangeGoalsRandomly() {
  const int n = static_cast<int>(humans_.size());
  const double two_pi = 2.0 * M_PI;
  for (int j = 0; j < n; ++j) {
    AgentState& human = humans_[j];
    if (human.v_pref == 0.0) continue;
    if (!(rng_.Random() <= params_.goal_change_chance)) continue;
    const double v_pref = human.v_pref;
    Eigen::Vector2d g;
    int tries = 0;
    while (true) {
      const double angle = rng_.Random() * two_pi;
      const double noise_x = (rng_.Random() - 0.5) * v_pref;
      const double noise_y = (rng_.Random() - 0.5) * v_pref;
      g = {params_.circle_radius * std::cos(angle) + noise_x,
           params_.circle_radius * std::sin(angle) + noise_y};
      if (IsClear(g, human.radius, /*skip=*/j)) break;
      CROWDRL_CHECK(++tries < kMaxPlacementTries,
                    "cannot place a goal: crowd too dense for env.circle_radius");
    }
    human.goal = g;
  }
}

StepResult CrowdEnv::Step(const Eigen::Vector2d& raw_action) {
  CROWDRL_CHECK(!done_, "Step() after the episode ended; call Reset()");
  CROWDRL_CHECK(!awaiting_predictions_,
                "Step() before SetPredictions() of a deferred gst observation");
  const int n = static_cast<int>(humans_.size());
  const double dt = params_.time_step;

  // 1. Clip the action to norm <= v_pref (CrowdNav++ clip_action).
  Eigen::Vector2d action = raw_action;
  const double norm = action.norm();
  if (norm > robot_.v_pref) {
    action = {action.x() / norm * robot_.v_pref,
              action.y() / norm * robot_.v_pref};
  }

  // 2. ORCA for every human on the pre-move snapshot.
  SnapshotCrowd();
  ComputeOrcaVelocities();

  // 3. Reward and outcome on the pre-move state.
  StepResult result;
  RewardInput in;
  in.time_step = dt;
  in.timeout = time_ >= params_.time_limit - 1.0;
  double d_min = std::numeric_limits<double>::infinity();
  risk_speeds_.clear();
  risk_distances_.clear();
  for (int i = 0; i < n; ++i) {
    const double centre = (humans_[i].position - robot_.position).norm();
    const double surface = centre - humans_[i].radius - robot_.radius;
    d_min = std::min(d_min, surface);
    if (surface < 0.0) in.collision = true;
    if (surface <= params_.robot.sensor_range) {
      // Risk field over visible humans (paper Eq. 2): speed and centre
      // distance of the current, pre-move state.
      risk_speeds_.push_back(humans_[i].velocity.norm());
      risk_distances_.push_back(centre);
    }
  }
  const double risk = RiskField(risk_speeds_.data(), risk_distances_.data(),
                                static_cast<int>(risk_speeds_.size()),
                                reward_.adaptive.sigma);
  in.d_min = d_min;
  in.d_goal = (robot_.position - robot_.goal).norm();
  in.reached_goal = in.d_goal < params_.goal_tolerance;
  in.potential = potential_;
  in.risk = risk;
  in.pred_k = predictions_.empty() ? 0 : FirstIntrusion(predictions_, nullptr);
  const RewardResult reward = ComputeReward(reward_, in);
  if (reward.potential_updated) potential_ = in.d_goal;
  if (params_.predictor == Predictor::kTruth || params_.intrusion_metrics) {
    double dist = 0.0;
    result.intrusion = FirstIntrusion(truth_future_, &dist) > 0;
    result.intrusion_dist = result.intrusion ? dist : 0.0;
  }
  result.terms = reward.terms;
  result.reward = reward.terms.total();
  result.outcome = reward.outcome;
  result.done = IsTerminal(reward.outcome);
  result.risk = risk;
  result.d_min = d_min;
  result.pred_k = in.pred_k;

  // Episode bookkeeping (time_ is still the start time of this step).
  episode_.steps += 1;
  episode_.episode_return += result.reward;
  episode_.term_sums += result.terms;
  episode_.path_length += action.norm() * dt;
  if (result.intrusion) {
    episode_.intrusion_steps += 1;
    episode_.intrusion_dist_sum += result.intrusion_dist;
  }
  if (result.done) {
    episode_.outcome = result.outcome;
    if (result.outcome == Outcome::kReachGoal) episode_.nav_time = time_;
  }

  // 4. Move everyone.
  robot_.position += action * dt;
  robot_.velocity = action;
  for (int j = 0; j < n; ++j) {
    humans_[j].position += roll_next_[j] * dt;
    humans_[j].velocity = roll_next_[j];
  }
  time_ += dt;
  step_count_ += 1;

  // 5. Observation, then 6. goal changes and respawns.
  BuildObservation(/*reset=*/false);
  if (params_.random_goal_changing && step_count_ % goal_change_steps_ == 0) {
    ChangeGoalsRandomly();
  }
  if (params_.end_goal_changing) {
    for (int i = 0; i < n; ++i) {
      if ((humans_[i].goal - humans_[i].position).norm() < humans_[i].radius) {
        humans_[i] = SpawnHuman(i);
        track_broken_[i] = 1;
      }
    }
  }
  done_ = result.done;
  return result;
}

}  // namespace crowdrl::env
