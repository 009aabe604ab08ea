#include "env/reward.h"

#include <algorithm>
#include <cmath>

namespace crowdrl::env {

const char* OutcomeName(Outcome outcome) {
  switch (outcome) {
    case Outcome::kNothing: return "nothing";
    case Outcome::kDanger: return "danger";
    case Outcome::kReachGoal: return "reach_goal";
    case Outcome::kCollision: return "collision";
    case Outcome::kTimeout: return "timeout";
  }
  return "unknown";
}

double RiskField(const double* speeds, const double* distances, int n,
                 double sigma) {
  const double inv_two_sigma_sq = 1.0 / (2.0 * sigma * sigma);
  double risk = 0.0;
  for (int i = 0; i < n; ++i) {
    risk += speeds[i] * std::exp(-distances[i] * distances[i] * inv_two_sigma_sq);
  }
  return risk;
}

double PotentialTerm(double factor, double potential, double d_goal) {
  return factor * (potential - d_goal);
}

double PredictionTerm(double base, int k, int offset) {
  if (k <= 0) return 0.0;
  return base / std::ldexp(1.0, k + offset);
}

double CrowdNavDangerTerm(double d_min, double zone, double factor, double dt) {
  return (d_min - zone) * factor * dt;
}

double TgrfDangerTerm(double d_min, double weight, double mu, double sigma) {
  const double z = d_min - mu;
  return weight * std::exp(-z * z / (2.0 * sigma * sigma));
}

double AdaptiveCollisionTerm(double risk, double scale, double floor) {
  const double r_col = scale * risk;
  return floor < 0.0 ? std::min(r_col, floor) : r_col;
}

double AdaptiveDiscTerm(double risk, double weight, double lambda,
                        double d_min) {
  return -weight * risk * std::exp(1.0 - lambda * d_min);
}

namespace {

// The shared skeleton of all three kinds: terminal outcomes first, then the
// danger zone *instead of* the potential term (the potential is not updated on
// such steps), then the potential term.
struct KindTerms {
  double collision;
  double zone;    // m, danger zone on d_min
  double danger;  // the danger-zone term when inside it
  double potential_factor;
  double pred;    // r_pred of this step
  bool pred_on_terminal;  // CrowdNav++ and TGRF add r_pred on every step
};

RewardResult Combine(const RewardParams& p, const RewardInput& in,
                     const KindTerms& k) {
  RewardResult r;
  if (in.timeout) {
    r.outcome = Outcome::kTimeout;
    r.terms.timeout = p.timeout_reward;
  } else if (in.collision) {
    r.outcome = Outcome::kCollision;
    r.terms.collision = k.collision;
  } else if (in.reached_goal) {
    r.outcome = Outcome::kReachGoal;
    r.terms.goal = p.success_reward;
  } else if (in.d_min < k.zone) {
    r.outcome = Outcome::kDanger;
    r.terms.disc = k.danger;
  } else {
    r.outcome = Outcome::kNothing;
    r.terms.pot = PotentialTerm(k.potential_factor, in.potential, in.d_goal);
    r.potential_updated = true;
  }
  if (k.pred_on_terminal || !IsTerminal(r.outcome)) r.terms.pred = k.pred;
  return r;
}

}  // namespace

RewardResult ComputeReward(const RewardParams& p, const RewardInput& in) {
  switch (p.kind) {
    case RewardKind::kCrowdNav: {
      const CrowdNavRewardParams& c = p.crowdnav;
      return Combine(
          p, in,
          {c.collision_penalty, c.danger_dist,
           CrowdNavDangerTerm(in.d_min, c.danger_dist, c.danger_penalty_factor,
                              in.time_step),
           c.potential_factor, PredictionTerm(c.pred_penalty, in.pred_k, 1),
           true});
    }
    case RewardKind::kTgrf: {
      const TgrfRewardParams& t = p.tgrf;
      return Combine(p, in,
                     {t.collision_penalty, t.zone,
                      TgrfDangerTerm(in.d_min, t.collision_penalty * t.intensity,
                                     t.mu, t.sigma),
                      t.potential_factor,
                      PredictionTerm(t.pred_penalty, in.pred_k, 1), true});
    }
    case RewardKind::kAdaptive: {
      const AdaptiveRewardParams& a = p.adaptive;
      const double r_col =
          AdaptiveCollisionTerm(in.risk, a.collision_scale, a.collision_floor);
      const double r_pred =
          a.pred_mode == AdaptivePredMode::kEquation
              ? PredictionTerm(r_col, in.pred_k, 0)
              : PredictionTerm(a.crowdnav_pred_penalty, in.pred_k, 1);
      return Combine(p, in,
                     {r_col, a.zone,
                      AdaptiveDiscTerm(in.risk, a.disc_weight, a.decay_rate,
                                       in.d_min),
                      a.potential_factor, r_pred, false});
    }
  }
  return {};
}

}  // namespace crowdrl::env
