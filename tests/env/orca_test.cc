// Tests for env/orca.h and env/orca_query.h: the ego-only ORCA query against
// velocities a reference RVO2 build returned, and small inline scenarios.
#include "env/orca.h"

#include <cmath>
#include <map>

#include "absl/strings/str_cat.h"
#include "common/csv.h"
#include "env/orca_query.h"
#include "env/params.h"
#include "gtest/gtest.h"
#include "tests/test_util.h"

namespace crowdrl::env {
namespace {

const std::vector<std::string> kCasesHeader = {
    "case", "neighbor_dist", "px", "py", "vx", "vy", "radius", "v_pref", "gx", "gy"};

TEST(OrcaTest, AgreesWithReferenceRvo2Velocities) {
  const auto cases = ReadNumericCsvFile(
      testing::SharedTestdata("orca_cases_small.csv"), kCasesHeader);
  ASSERT_TRUE(cases.ok()) << cases.status();
  const auto expected = ReadNumericCsvFile(
      testing::SharedTestdata("orca_expected_small.csv"), {"case", "vx", "vy"});
  ASSERT_TRUE(expected.ok()) << expected.status();
  ASSERT_EQ(cases->rows.size(), expected->rows.size());

  std::map<double, std::vector<int>> groups;
  for (size_t r = 0; r < cases->rows.size(); ++r) {
    groups[cases->rows[r][0]].push_back(static_cast<int>(r));
  }
  std::vector<Eigen::Vector2d> got(cases->rows.size());
  for (const auto& [id, rows] : groups) {
    std::vector<OrcaAgentSpec> agents;
    for (int r : rows) {
      const auto& row = cases->rows[r];
      agents.push_back({row[1], {row[2], row[3]}, {row[4], row[5]}, row[6],
                        row[7], {row[8], row[9]}});
    }
    const auto v = EgoOrcaVelocities(agents, HumanParams{}, 0.25);
    for (size_t k = 0; k < rows.size(); ++k) got[rows[k]] = v[k];
  }
  int within_1e4 = 0;
  for (size_t r = 0; r < got.size(); ++r) {
    ASSERT_EQ(expected->rows[r][0], cases->rows[r][0]);
    const double err = std::max(std::fabs(got[r].x() - expected->rows[r][1]),
                                std::fabs(got[r].y() - expected->rows[r][2]));
    EXPECT_LE(err, 1e-2) << "row " << r;
    within_1e4 += err <= 1e-4;
  }
  EXPECT_GE(within_1e4, 0.99 * got.size());
}

OrcaQuery Ego(Vec2f position, Vec2f velocity, Vec2f pref) {
  OrcaQuery q;
  q.position = position;
  q.velocity = velocity;
  q.pref_velocity = pref;
  q.radius = 0.46f;
  q.max_speed = 1.0f;
  q.neighbor_dist = 10.0f;
  q.time_horizon = 5.0f;
  q.time_step = 0.25f;
  return q;
}

TEST(OrcaTest, WithoutNeighboursReturnsPreferredVelocityWithinMaxSpeed) {
  OrcaSolver solver;
  const Vec2f slow = solver.ComputeVelocity(Ego({0, 0}, {0, 0}, {0.3f, 0.4f}), nullptr, 0);
  EXPECT_FLOAT_EQ(slow.x, 0.3f);
  EXPECT_FLOAT_EQ(slow.y, 0.4f);
  OrcaQuery fast = Ego({0, 0}, {0, 0}, {3.0f, 4.0f});
  const Vec2f clipped = solver.ComputeVelocity(fast, nullptr, 0);
  EXPECT_NEAR(clipped.x, 0.6f, 1e-6);
  EXPECT_NEAR(clipped.y, 0.8f, 1e-6);
}

TEST(OrcaTest, IgnoresAgentsBeyondNeighbourDistance) {
  OrcaSolver solver;
  OrcaQuery q = Ego({0, 0}, {1, 0}, {1, 0});
  q.neighbor_dist = 2.0f;
  // Head-on at 3 m: outside 2 m, so no constraint.
  const OrcaNeighbor far{{3.0f, 0.0f}, {-1.0f, 0.0f}, 0.46f};
  const Vec2f v = solver.ComputeVelocity(q, &far, 1);
  EXPECT_FLOAT_EQ(v.x, 1.0f);
  EXPECT_FLOAT_EQ(v.y, 0.0f);
  q.neighbor_dist = 5.0f;
  const Vec2f avoided = solver.ComputeVelocity(q, &far, 1);
  EXPECT_GT(std::fabs(avoided.y), 1e-3);
}

TEST(OrcaTest, HeadOnAgentsPassWithoutContact) {
  // Two agents swap sides, each stepping with its own ORCA velocity.
  std::vector<OrcaAgentSpec> agents(2);
  agents[0].position = {-4.0, 0.0};
  agents[0].goal = {4.0, 0.0};
  agents[1].position = {4.0, 0.01};
  agents[1].goal = {-4.0, 0.01};
  double closest = 1e9;
  for (int step = 0; step < 80; ++step) {
    const auto v = EgoOrcaVelocities(agents, HumanParams{}, 0.25);
    for (int i = 0; i < 2; ++i) {
      agents[i].velocity = v[i];
      agents[i].position += v[i] * 0.25;
    }
    closest = std::min(closest, (agents[0].position - agents[1].position).norm());
  }
  EXPECT_GT(closest, 0.6);  // the two 0.3 m bodies never touch
  EXPECT_LT((agents[0].position - agents[0].goal).norm(), 0.5);
  EXPECT_LT((agents[1].position - agents[1].goal).norm(), 0.5);
}

TEST(OrcaTest, InfeasibleCrowdFallsBackToFiniteBoundedVelocity) {
  // Ego squeezed by overlapping agents on all sides: the 2-D program is
  // infeasible and the 3-D fallback must still give a velocity <= max speed.
  OrcaSolver solver;
  std::vector<OrcaNeighbor> ring;
  for (int i = 0; i < 6; ++i) {
    const float a = static_cast<float>(i) * 1.0471976f;
    ring.push_back({{0.5f * std::cos(a), 0.5f * std::sin(a)},
                    {-std::cos(a), -std::sin(a)},
                    0.46f});
  }
  const Vec2f v = solver.ComputeVelocity(Ego({0, 0}, {0, 0}, {1, 0}), ring.data(),
                                         static_cast<int>(ring.size()));
  EXPECT_TRUE(std::isfinite(v.x) && std::isfinite(v.y));
  EXPECT_LE(std::sqrt(v.x * v.x + v.y * v.y), 1.0f + 1e-5f);
}

}  // namespace
}  // namespace crowdrl::env
