// CrowdEnv: one CrowdNav++-faithful crowd-navigation episode at a time.
// A holonomic robot (invisible to the humans) crosses an arena of circle-
// crossing ORCA pedestrians. Facts reproduced (docs/simulator.md):
//  - reset draws from numpy-legacy MT19937 in CrowdNav++'s order, so a seed
//    gives CrowdNav++'s initial crowd;
//  - one Step(): clip the action, ORCA for every human on the pre-move
//    snapshot, reward and outcome on the pre-move state, move everyone,
//    build the observation, then goal changes (every goal_change_period) and
//    respawns of humans at their goals;
//  - with crowdnav_quirks, each human's ORCA solver is built at its first use
//    and keeps the shared neighbour distance current then and the radii the
//    other humans had then.
//
// Observation: a flat float vector of ObservationSize() values:
//   [0, 7)    robot node: px, py, radius, gx, gy, v_pref, theta   (m, m/s, rad)
//   [7, 9)    robot velocity: vx, vy                              (m/s)
//   [9, 9+H*S) H = human_num slots of S floats, sorted by current distance:
//             S = 2 (predictor none): current position relative to the robot;
//             S = 2(K+1) (const_vel, truth, gst): current then K predicted
//             positions, each relative to the robot's current position (m).
//             Invisible or absent humans are written as 15 in every number.
//   [9+H*S, 9+H*S+H) visibility mask per slot (1 visible, 0 not); visible
//             humans come first.
//   [9+H*S+H]  number of visible humans (0 when none; CrowdNav++ writes 1).
#ifndef CROWDRL_ENV_CROWD_ENV_H_
#define CROWDRL_ENV_CROWD_ENV_H_

#include <cstdint>
#include <vector>

#include "Eigen/Core"
#include "env/orca.h"
#include "env/params.h"
#include "env/reward.h"
#include "env/rng.h"
#include "env/trajectory_predictor.h"

namespace crowdrl::env {

struct AgentState {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // m
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  // m/s
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();      // m
  double radius = 0.0;  // m
  double v_pref = 0.0;  // m/s
};

// The robot's belief of one human (CrowdNav++ last_human_states): the true
// state while visible, else the last seen state moved on at its velocity;
// never seen: (15, 15), zero velocity, radius 0.3.
struct BeliefState {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();
  double radius = 0.0;
};

// What one Step() produced.
struct StepResult {
  double reward = 0.0;
  RewardTerms terms;
  Outcome outcome = Outcome::kNothing;
  bool done = false;
  double risk = 0.0;   // C(sigma) of reward.adaptive.sigma, visible humans
  double d_min = 0.0;  // m, smallest surface distance (inf without humans)
  int pred_k = 0;      // earliest predicted intrusion step (0 = none)
  // Ground-truth intrusion (needs env.intrusion_metrics or predictor truth):
  bool intrusion = false;
  double intrusion_dist = 0.0;  // m, min centre distance over intruded pairs
};

// Per-episode bookkeeping for the evaluation metrics (paper Section 4.2).
struct EpisodeSummary {
  uint32_t seed = 0;
  Outcome outcome = Outcome::kNothing;
  int steps = 0;
  double nav_time = 0.0;     // s, start time of the step that reached the goal
  double path_length = 0.0;  // m, robot path over the episode
  int intrusion_steps = 0;
  double intrusion_dist_sum = 0.0;  // m, sum over intrusion steps
  double episode_return = 0.0;
  RewardTerms term_sums;
};

class CrowdEnv {
 public:
  // What human j's ORCA solver holds (CrowdNav++ builds it at first use).
  struct HumanSolver {
    bool built = false;
    float neighbor_dist = 0.0f;  // m
    std::vector<float> radii;    // ORCA radius of every human when built
  };

  // With predictor kGst the model is PredictorFor(params), which must
  // succeed (callers check it first; config validation does).
  CrowdEnv(const EnvParams& params, const RewardParams& reward);

  static int SlotSize(const EnvParams& params);
  static int ObservationSize(const EnvParams& params);

  // Starts an episode: np.random.seed(seed), robot, crowd, observation.
  void Reset(uint32_t seed);
  // Advances one time step with the desired robot velocity (m/s), scaled
  // down to v_pref. Precondition: Reset() was called and !done().
  StepResult Step(const Eigen::Vector2d& action);

  const std::vector<float>& observation() const { return observation_; }
  const AgentState& robot() const { return robot_; }
  const std::vector<AgentState>& humans() const { return humans_; }
  // Visibility of each human (by index) at the last observation.
  const std::vector<uint8_t>& visible() const { return visible_; }
  const std::vector<BeliefState>& belief() const { return belief_; }
  // Predicted absolute positions at the last observation: [human][k-1], for
  // visible humans (others unset); empty for predictor none.
  const std::vector<Eigen::Vector2d>& predictions() const { return predictions_; }
  // The ground-truth future of every human ([human][k-1], absolute) at the
  // last observation; filled with predictor truth or env.intrusion_metrics.
  const std::vector<Eigen::Vector2d>& truth_future() const { return truth_future_; }

  // The last history_steps() observations, oldest first, in the layout of
  // env/trajectory_predictor.h: positions [T][H][2] (m, absolute), valid
  // [T][H] (seen then, on the human's current track).
  int history_steps() const { return history_steps_; }
  const std::vector<float>& history_positions() const { return history_pos_; }
  const std::vector<uint8_t>& history_valid() const { return history_valid_; }
  // Track id of each human at the newest frame: 0 at reset, +1 at each
  // respawn (a new person in the same slot).
  const std::vector<int32_t>& tracks() const { return tracks_; }

  // Predictor kGst. By default every observation calls the model for this
  // env alone. With deferred predictions (EnvBatch: one batched call for all
  // its envs) an observation leaves its predicted slots pending until
  // SetPredictions; Step() refuses to run while they are.
  void set_defer_predictions(bool defer) { defer_predictions_ = defer; }
  bool awaiting_predictions() const { return awaiting_predictions_; }
  // `absolute` [H][K][2]: predicted positions (m); read for visible humans.
  void SetPredictions(const float* absolute);
  double time() const { return time_; }  // s, sim time
  int step_count() const { return step_count_; }
  bool done() const { return done_; }
  uint32_t seed() const { return seed_; }
  const EpisodeSummary& episode() const { return episode_; }
  const EnvParams& params() const { return params_; }
  const RewardParams& reward_params() const { return reward_; }
  // The neighbour distance CrowdNav++'s shared config holds now (m): the last
  // drawn one, which a solver built now would take under the quirks.
  double shared_neighbor_dist() const { return shared_neighbor_dist_; }
  const HumanSolver& solver(int j) const { return solvers_[j]; }
  // ORCA radius of an agent of body radius r: r + 0.01 + safety space.
  float OrcaRadius(double radius) const;

 private:
  void GenerateRobot();
  // Draws attributes and a circle-crossing start for human `index`; the
  // spawn keeps clear of the robot and every human in humans_ (position and
  // goal), including a human still standing at `index`.
  AgentState SpawnHuman(int index);
  void ChangeGoalsRandomly();
  // True when `point` keeps radius + other radius + discomfort_dist from the
  // robot and every human but `skip`, both their positions and goals.
  bool IsClear(const Eigen::Vector2d& point, double radius, int skip) const;
  void EnsureSolver(int j);
  Eigen::Vector2d HumanOrcaVelocity(int j, const Eigen::Vector2d* positions,
                                    const Eigen::Vector2d* velocities);
  // roll_pos_/roll_vel_ := the crowd now (building solvers at first use);
  // roll_next_ := every human's ORCA velocity for that snapshot.
  void SnapshotCrowd();
  void ComputeOrcaVelocities();
  void RollOutTruth(std::vector<Eigen::Vector2d>* future);
  void BuildObservation(bool reset);
  // Shifts the history one frame and appends the current one.
  void PushHistoryFrame();
  // The flat observation from the current state and predictions_.
  void WriteObservation();
  // The K predicted positions of human i into its slot `dst`.
  void WritePredictedSlot(int i, float* dst) const;
  // Earliest k with a position in `future` (visible humans) within
  // pred_radius of the robot; *min_dist gets the closest such distance.
  int FirstIntrusion(const std::vector<Eigen::Vector2d>& future,
                     double* min_dist) const;

  EnvParams params_;
  RewardParams reward_;
  int goal_change_steps_;
  NumpyRandom rng_;
  OrcaSolver solver_;
  std::vector<OrcaNeighbor> neighbor_scratch_;

  uint32_t seed_ = 0;
  AgentState robot_;
  std::vector<AgentState> humans_;
  std::vector<double> drawn_neighbor_dist_;  // m, each human's own draw
  std::vector<HumanSolver> solvers_;
  double shared_neighbor_dist_ = 0.0;

  std::vector<BeliefState> belief_;
  std::vector<uint8_t> visible_;
  std::vector<Eigen::Vector2d> predictions_;   // [H * K]
  std::vector<Eigen::Vector2d> truth_future_;  // [H * K], intrusion metrics
  std::vector<Eigen::Vector2d> roll_pos_, roll_vel_, roll_next_;
  std::vector<int> order_;
  // Speeds and centre distances of the humans the risk field sees this step.
  std::vector<double> risk_speeds_, risk_distances_;
  std::vector<float> observation_;

  TrajectoryPredictorPtr predictor_;  // kGst only
  bool defer_predictions_ = false;
  bool awaiting_predictions_ = false;
  std::vector<float> predict_scratch_;  // [H][K][2]
  int history_steps_ = 0;
  std::vector<float> history_pos_;       // [T][H][2]
  std::vector<uint8_t> history_valid_;   // [T][H]
  std::vector<uint8_t> track_broken_;    // respawned since the last frame
  std::vector<int32_t> tracks_;

  double time_ = 0.0;
  int step_count_ = 0;
  double potential_ = 0.0;  // m, d_goal at the last potential update
  bool done_ = true;
  EpisodeSummary episode_;
};

}  // namespace crowdrl::env

#endif  // CROWDRL_ENV_CROWD_ENV_H_
