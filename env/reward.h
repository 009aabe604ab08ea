// The three reward functions of crowdrl, each term its own small function:
//  - kCrowdNav: CrowdNav++ fixed weights (Liu et al., ICRA 2023);
//  - kTgrf:     transformable Gaussian reward (Kim et al., Sensors 2024);
//  - kAdaptive: the paper's risk field C(sigma) (Eq. 2), r_col (Eq. 3),
//               r_disc (Eq. 4, as a penalty), r_pred (Eq. 5), r_pot (Eq. 6,
//               progress rewarded) combined as Eq. 7.
// All rewards are computed on the pre-move state of a step (CrowdNav++ order).
// Reward units are CrowdNav++'s (dimensionless); distances in m, times in s.
#ifndef CROWDRL_ENV_REWARD_H_
#define CROWDRL_ENV_REWARD_H_

#include <array>
#include <cstdint>

#include "env/params.h"

namespace crowdrl::env {

// Step outcome, highest priority first: Timeout > Collision > ReachGoal >
// Danger (inside the reward's zone) > Nothing.
enum class Outcome : uint8_t { kNothing, kDanger, kReachGoal, kCollision, kTimeout };
const char* OutcomeName(Outcome outcome);
inline bool IsTerminal(Outcome o) {
  return o == Outcome::kReachGoal || o == Outcome::kCollision ||
         o == Outcome::kTimeout;
}

// Each term of one step's reward, reported separately. total() is the reward.
// The terms by name, in one order everywhere: metrics labels, JSON, docs.
inline constexpr int kNumRewardTerms = 6;
inline constexpr const char* kRewardTermNames[kNumRewardTerms] = {"goal", "collision", "timeout",
                                                                  "disc", "pred",      "pot"};

struct RewardTerms {
  double goal = 0.0;       // ReachGoal bonus
  double collision = 0.0;  // collision penalty
  double timeout = 0.0;    // timeout reward
  double disc = 0.0;       // danger / confined-zone (discomfort) term
  double pred = 0.0;       // predicted-intrusion penalty r_pred
  double pot = 0.0;        // potential (progress) term
  double total() const { return goal + collision + timeout + disc + pred + pot; }
  // In the order of kRewardTermNames.
  std::array<double, kNumRewardTerms> values() const {
    return {goal, collision, timeout, disc, pred, pot};
  }
  RewardTerms& operator+=(const RewardTerms& o) {
    goal += o.goal; collision += o.collision; timeout += o.timeout;
    disc += o.disc; pred += o.pred; pot += o.pot;
    return *this;
  }
};

// What the reward needs from the pre-move state of a step.
struct RewardInput {
  bool timeout = false;     // time at the start of the step >= limit - 1
  bool collision = false;   // some surface distance < 0
  bool reached_goal = false;
  double d_min = 0.0;       // m, smallest robot-human surface distance
  double d_goal = 0.0;      // m, robot centre to goal now
  double potential = 0.0;   // m, d_goal when the potential was last updated
  double risk = 0.0;        // C(sigma) over visible humans (adaptive)
  int pred_k = 0;           // earliest k in 1..K of a predicted intrusion; 0 none
  double time_step = 0.25;  // s
};

struct RewardResult {
  RewardTerms terms;
  Outcome outcome = Outcome::kNothing;
  bool potential_updated = false;  // the potential term was used this step
};

// C(sigma) = sum_i v_i exp(-d_i^2 / (2 sigma^2)) (paper Eq. 2) over the n
// visible humans: speeds[i] in m/s, centre distances[i] in m.
double RiskField(const double* speeds, const double* distances, int n,
                 double sigma);
// factor * (previous d_goal - current d_goal): positive for progress.
double PotentialTerm(double factor, double potential, double d_goal);
// base / 2^(k + offset) for a predicted intrusion at step k >= 1, else 0.
double PredictionTerm(double base, int k, int offset);
// CrowdNav++ danger: (d_min - zone) * factor * dt (negative inside the zone).
double CrowdNavDangerTerm(double d_min, double zone, double factor, double dt);
// TGRF: weight * exp(-(d_min - mu)^2 / (2 sigma^2)), weight < 0.
double TgrfDangerTerm(double d_min, double weight, double mu, double sigma);
// Adaptive r_col = scale * C, capped at `floor` when floor < 0 (Eq. 3).
double AdaptiveCollisionTerm(double risk, double scale, double floor);
// Adaptive r_disc = -weight * C * exp(1 - lambda * d_min) (Eq. 4 as a penalty).
double AdaptiveDiscTerm(double risk, double weight, double lambda, double d_min);

// The step reward of the configured kind.
RewardResult ComputeReward(const RewardParams& params, const RewardInput& in);

}  // namespace crowdrl::env

#endif  // CROWDRL_ENV_REWARD_H_
