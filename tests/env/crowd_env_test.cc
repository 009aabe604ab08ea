// Tests for env/crowd_env.h: CrowdNav++ initial crowds, step order,
// observation layout, predictors, goal changes, respawns and the quirks.
#include "env/crowd_env.h"

#include <cmath>
#include <cstring>

#include "env/robot_policy.h"
#include "gtest/gtest.h"
#include "tests/test_util.h"

namespace crowdrl::env {
namespace {

using ::crowdrl::testing::Field;

constexpr int kMaxSteps = 200;  // > the 197 steps of a 50 s episode

TEST(CrowdEnvTest, ReproducesCrowdNavInitialCrowds) {
  const auto root = testing::ParseJsonOrDie(testing::ReadFileOrDie(
      testing::SharedTestdata("crowdnav_initial_states.json")));
  const auto& scenarios = Field(root, "scenarios").list_value().values();
  ASSERT_GE(scenarios.size(), 4);
  for (const auto& sc : scenarios) {
    EnvParams p;
    p.human_num = static_cast<int>(Field(sc, "humans").number_value());
    p.randomize_attributes = Field(sc, "randomize_attributes").bool_value();
    CrowdEnv env(p, RewardParams{});
    const uint32_t seed = static_cast<uint32_t>(Field(sc, "seed").number_value());
    SCOPED_TRACE(seed);
    env.Reset(seed);
    const auto& robot = Field(sc, "robot");
    EXPECT_NEAR(env.robot().position.x(), Field(robot, "px").number_value(), 1e-9);
    EXPECT_NEAR(env.robot().position.y(), Field(robot, "py").number_value(), 1e-9);
    EXPECT_NEAR(env.robot().goal.x(), Field(robot, "gx").number_value(), 1e-9);
    EXPECT_NEAR(env.robot().goal.y(), Field(robot, "gy").number_value(), 1e-9);
    const auto& humans = Field(sc, "human_list").list_value().values();
    ASSERT_EQ(env.humans().size(), humans.size());
    for (int i = 0; i < humans.size(); ++i) {
      const AgentState& h = env.humans()[i];
      EXPECT_NEAR(h.position.x(), Field(humans[i], "px").number_value(), 1e-9) << i;
      EXPECT_NEAR(h.position.y(), Field(humans[i], "py").number_value(), 1e-9) << i;
      EXPECT_NEAR(h.goal.x(), Field(humans[i], "gx").number_value(), 1e-9) << i;
      EXPECT_NEAR(h.goal.y(), Field(humans[i], "gy").number_value(), 1e-9) << i;
      EXPECT_NEAR(h.radius, Field(humans[i], "radius").number_value(), 1e-12) << i;
      EXPECT_NEAR(h.v_pref, Field(humans[i], "v_pref").number_value(), 1e-12) << i;
    }
  }
}

TEST(CrowdEnvTest, ObservationLayoutSortsVisibleHumansAndMasksTheRest) {
  EnvParams p;
  CrowdEnv env(p, RewardParams{});
  ASSERT_EQ(CrowdEnv::SlotSize(p), 12);  // current + 5 predicted positions
  ASSERT_EQ(CrowdEnv::ObservationSize(p), 9 + 20 * 12 + 20 + 1);
  int checked = 0;
  for (uint32_t seed = 1425; seed < 1445; ++seed) {
    env.Reset(seed);
    for (int step = 0; step < 10 && !env.done(); ++step) {
      const std::vector<float>& obs = env.observation();
      EXPECT_FLOAT_EQ(obs[0], static_cast<float>(env.robot().position.x()));
      EXPECT_FLOAT_EQ(obs[3], static_cast<float>(env.robot().goal.x()));
      EXPECT_FLOAT_EQ(obs[2], 0.3f);
      EXPECT_FLOAT_EQ(obs[7], static_cast<float>(env.robot().velocity.x()));
      const float* slots = obs.data() + 9;
      const float* mask = slots + 20 * 12;
      int visible = 0;
      for (int i = 0; i < 20; ++i) visible += env.visible()[i];
      EXPECT_EQ(mask[20], static_cast<float>(visible));
      double last = -1.0;
      for (int s = 0; s < 20; ++s) {
        const float* slot = slots + s * 12;
        if (s < visible) {
          EXPECT_EQ(mask[s], 1.0f);
          const double d = std::hypot(slot[0], slot[1]);
          EXPECT_GE(d, last);
          last = d;
          EXPECT_LE(d, 5.0 + 0.3 + 0.5 + 1e-6);  // sensor + both radii
        } else {
          EXPECT_EQ(mask[s], 0.0f);
          for (int k = 0; k < 12; ++k) EXPECT_EQ(slot[k], 15.0f);
        }
      }
      checked += visible;
      env.Step({0.5, 0.0});
    }
  }
  EXPECT_GT(checked, 0);
}

TEST(CrowdEnvTest, NonePredictorHasTwoNumbersPerSlot) {
  EnvParams p;
  p.predictor = Predictor::kNone;
  p.human_num = 10;
  CrowdEnv env(p, RewardParams{});
  env.Reset(1427);
  EXPECT_EQ(env.observation().size(), 9u + 10 * 3 + 1);
  EXPECT_TRUE(env.predictions().empty());
}

TEST(CrowdEnvTest, ConstVelPredictsWithVelocitySeenAtPreviousObservation) {
  EnvParams p;
  CrowdEnv env(p, RewardParams{});
  int checked = 0;
  for (uint32_t seed = 1425; seed < 1435; ++seed) {
    env.Reset(seed);
    env.Step({0.0, 0.0});
    if (env.done()) continue;
    std::vector<Eigen::Vector2d> seen(20);
    std::vector<uint8_t> was_visible = env.visible();
    for (int i = 0; i < 20; ++i) seen[i] = env.humans()[i].velocity;
    env.Step({0.0, 0.0});
    if (env.done()) continue;
    for (int i = 0; i < 20; ++i) {
      if (!was_visible[i] || !env.visible()[i]) continue;
      for (int k = 1; k <= 5; ++k) {
        const Eigen::Vector2d expected =
            env.humans()[i].position + (k * 0.25) * seen[i];
        EXPECT_NEAR((env.predictions()[i * 5 + k - 1] - expected).norm(), 0.0, 1e-12);
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 0);
}

TEST(CrowdEnvTest, TruthPredictionsAreTheCrowdsActualFuture) {
  EnvParams p;
  p.predictor = Predictor::kTruth;
  p.random_goal_changing = false;
  p.end_goal_changing = false;
  CrowdEnv env(p, RewardParams{});
  int checked = 0;
  for (uint32_t seed = 1425; seed < 1430; ++seed) {
    env.Reset(seed);
    env.Step({0.0, 0.0});
    const std::vector<Eigen::Vector2d> predicted = env.predictions();
    const std::vector<uint8_t> visible = env.visible();
    for (int k = 1; k <= 5 && !env.done(); ++k) {
      env.Step({0.0, 0.0});  // the robot is invisible: it cannot change them
      for (int i = 0; i < 20; ++i) {
        if (!visible[i]) continue;
        EXPECT_EQ(predicted[i * 5 + k - 1], env.humans()[i].position);
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 0);
}

TEST(CrowdEnvTest, TimesOutAfter197StepsWithoutHumans) {
  EnvParams p;
  p.human_num = 0;
  CrowdEnv env(p, RewardParams{});
  env.Reset(1425);
  ZeroPolicy zero;
  StepResult last;
  int steps = 0;
  while (!env.done() && steps < kMaxSteps) {
    last = env.Step(zero.Act(env));
    ++steps;
  }
  EXPECT_EQ(steps, 197);
  EXPECT_EQ(last.outcome, Outcome::kTimeout);
  EXPECT_EQ(env.episode().outcome, Outcome::kTimeout);
  EXPECT_DOUBLE_EQ(env.episode().episode_return, 0.0);
}

TEST(CrowdEnvTest, GoalPolicyReachesGoalWithNavTimeAndPathLength) {
  EnvParams p;
  p.human_num = 0;
  CrowdEnv env(p, RewardParams{});
  env.Reset(1426);
  const double start_dist = (env.robot().goal - env.robot().position).norm();
  GoalPolicy goal;
  StepResult last;
  int steps = 0;
  std::vector<double> d_goal;  // at the start of each step
  while (!env.done() && steps < kMaxSteps) {
    d_goal.push_back((env.robot().goal - env.robot().position).norm());
    last = env.Step(goal.Act(env));
    ++steps;
  }
  ASSERT_EQ(last.outcome, Outcome::kReachGoal);
  ASSERT_GE(steps, 2);
  EXPECT_DOUBLE_EQ(last.terms.goal, 10.0);
  const EpisodeSummary& e = env.episode();
  EXPECT_DOUBLE_EQ(e.nav_time, (steps - 1) * 0.25);
  // The goal is reached on the pre-move state, within 0.3 m; the last step
  // still moves (onto the goal).
  EXPECT_NEAR(e.path_length, start_dist, 0.3 + 1e-9);
  // Potential terms telescope up to the last step before the goal.
  EXPECT_NEAR(e.term_sums.pot, 2.0 * (start_dist - d_goal[steps - 2]), 1e-9);
  EXPECT_LT(d_goal[steps - 1], 0.3);
}

TEST(CrowdEnvTest, RewardUsesPreMoveState) {
  EnvParams p;
  RewardParams r;
  r.kind = RewardKind::kAdaptive;
  CrowdEnv env(p, r);
  int checked = 0;
  for (uint32_t seed = 1425; seed < 1430; ++seed) {
    env.Reset(seed);
    for (int step = 0; step < 40 && !env.done(); ++step) {
      double d_min = 1e9, risk = 0.0;
      for (const AgentState& h : env.humans()) {
        const double centre = (h.position - env.robot().position).norm();
        const double surface = centre - h.radius - 0.3;
        d_min = std::min(d_min, surface);
        if (surface <= 5.0) {
          risk += h.velocity.norm() * std::exp(-centre * centre / (2 * 64.0));
        }
      }
      const StepResult res = env.Step({0.7, 0.7});
      EXPECT_DOUBLE_EQ(res.d_min, d_min);
      EXPECT_NEAR(res.risk, risk, 1e-12);
      ++checked;
    }
  }
  EXPECT_GT(checked, 50);
}

TEST(CrowdEnvTest, SameSeedGivesByteIdenticalEpisodes) {
  EnvParams p;
  p.predictor = Predictor::kTruth;
  CrowdEnv a(p, RewardParams{}), b(p, RewardParams{}), c(p, RewardParams{});
  a.Reset(2425);
  b.Reset(2425);
  c.Reset(2426);
  EXPECT_NE(a.observation(), c.observation());
  OrcaRobotPolicy pa, pb;
  pa.Reset(a);
  pb.Reset(b);
  for (int step = 0; step < kMaxSteps && !a.done(); ++step) {
    const StepResult ra = a.Step(pa.Act(a));
    const StepResult rb = b.Step(pb.Act(b));
    ASSERT_EQ(std::memcmp(&ra.reward, &rb.reward, sizeof(double)), 0);
    ASSERT_EQ(a.observation().size(), b.observation().size());
    ASSERT_EQ(std::memcmp(a.observation().data(), b.observation().data(),
                          a.observation().size() * sizeof(float)),
              0)
        << "step " << step;
  }
  EXPECT_TRUE(b.done());
}

TEST(CrowdEnvTest, QuirksMakeInitialSolversShareTheLastDrawnNeighbourDistance) {
  EnvParams p;
  CrowdEnv quirky(p, RewardParams{});
  quirky.Reset(1425);
  const double last_drawn = quirky.shared_neighbor_dist();
  quirky.Step({0.0, 0.0});
  for (int j = 0; j < 20; ++j) {
    ASSERT_TRUE(quirky.solver(j).built);
    EXPECT_FLOAT_EQ(quirky.solver(j).neighbor_dist, static_cast<float>(last_drawn));
  }
  p.crowdnav_quirks = false;
  CrowdEnv plain(p, RewardParams{});
  plain.Reset(1425);
  plain.Step({0.0, 0.0});
  int distinct = 0;
  for (int j = 1; j < 20; ++j) {
    distinct += plain.solver(j).neighbor_dist != plain.solver(0).neighbor_dist;
  }
  EXPECT_GT(distinct, 10);
}

TEST(CrowdEnvTest, GoalsChangeOnlyAtTheGoalChangePeriod) {
  EnvParams p;
  p.end_goal_changing = false;
  CrowdEnv env(p, RewardParams{});
  int episodes_checked = 0;
  for (uint32_t seed = 1425; seed < 1465 && episodes_checked < 3; ++seed) {
    env.Reset(seed);
    std::vector<Eigen::Vector2d> goals;
    for (const AgentState& h : env.humans()) goals.push_back(h.goal);
    bool changed_early = false;
    for (int step = 1; step < 20 && !env.done(); ++step) {
      env.Step({0.0, 0.0});
      for (int i = 0; i < 20; ++i) changed_early |= env.humans()[i].goal != goals[i];
    }
    if (env.done()) continue;
    EXPECT_FALSE(changed_early);
    env.Step({0.0, 0.0});  // step 20: t = 5 s
    int changed = 0;
    for (int i = 0; i < 20; ++i) changed += env.humans()[i].goal != goals[i];
    EXPECT_GT(changed, 0);
    EXPECT_LT(changed, 20);
    ++episodes_checked;
  }
  EXPECT_EQ(episodes_checked, 3);
}

TEST(CrowdEnvTest, HumansAtTheirGoalAreRespawnedAndOthersKeepStaleRadii) {
  EnvParams p;
  p.random_goal_changing = false;
  p.robot.radius = 0.01;  // keep the standing robot out of the way
  CrowdEnv env(p, RewardParams{});
  int respawns = 0, stale = 0;
  for (uint32_t seed = 1425; seed < 1445; ++seed) {
    env.Reset(seed);
    for (int step = 0; step < kMaxSteps && !env.done(); ++step) {
      std::vector<double> radii;
      for (const AgentState& h : env.humans()) radii.push_back(h.radius);
      env.Step({0.0, 0.0});
      for (int i = 0; i < 20; ++i) {
        const AgentState& h = env.humans()[i];
        EXPECT_GE((h.goal - h.position).norm(), h.radius);
        if (h.radius != radii[i]) {
          ++respawns;
          // Every other built solver still holds the old radius.
          for (int j = 0; j < 20; ++j) {
            if (j == i || !env.solver(j).built) continue;
            stale += env.solver(j).radii[i] == env.OrcaRadius(radii[i]);
          }
        }
      }
    }
  }
  EXPECT_GT(respawns, 0);
  EXPECT_GT(stale, 0);
}

}  // namespace
}  // namespace crowdrl::env
