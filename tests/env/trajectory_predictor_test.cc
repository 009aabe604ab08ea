// Tests for the predictor seam (env/trajectory_predictor.h): the env's
// observed history, externally supplied predictions in the observation and
// r_pred, deferred batched predictions in EnvBatch, the loader registry.
// A scripted predictor stands in for the model (env/ has no LibTorch).
#include "env/trajectory_predictor.h"

#include <cmath>
#include <cstring>

#include "env/crowd_env.h"
#include "env/env_batch.h"
#include "gtest/gtest.h"

namespace crowdrl::env {
namespace {

// Predicts p_T + k * (p_T - p_(T-1)) where both frames are valid, else p_T;
// counts its calls and the largest batch it saw.
class LinearPredictor final : public TrajectoryPredictor {
 public:
  int history_steps() const override { return 4; }
  int horizon() const override { return 5; }
  double time_step() const override { return 0.25; }
  void Predict(int batch, int humans, const float* positions, const uint8_t* valid,
               float* out) const override {
    ++calls;
    largest_batch = std::max(largest_batch, batch);
    const int t = history_steps();
    for (int b = 0; b < batch; ++b) {
      for (int i = 0; i < humans; ++i) {
        const float* now = positions + 2 * ((b * t + t - 1) * humans + i);
        const float* before = positions + 2 * ((b * t + t - 2) * humans + i);
        const bool moving = valid[(b * t + t - 2) * humans + i] && valid[(b * t + t - 1) * humans + i];
        for (int k = 1; k <= horizon(); ++k) {
          float* o = out + 2 * ((b * humans + i) * horizon() + k - 1);
          o[0] = now[0] + (moving ? k * (now[0] - before[0]) : 0.0f);
          o[1] = now[1] + (moving ? k * (now[1] - before[1]) : 0.0f);
        }
      }
    }
  }
  mutable int calls = 0;
  mutable int largest_batch = 0;
};

std::shared_ptr<LinearPredictor> InstallLinearPredictor() {
  auto model = std::make_shared<LinearPredictor>();
  RegisterPredictorLoader([model](const std::string& path) -> absl::StatusOr<TrajectoryPredictorPtr> {
    if (path != "linear.model") return absl::NotFoundError("no such model " + path);
    return model;
  });
  return model;
}

EnvParams GstParams() {
  EnvParams p;
  p.human_num = 10;
  p.predictor = Predictor::kGst;
  p.predictor_model = "linear.model";
  return p;
}

TEST(TrajectoryPredictorTest, PredictorForChecksTheModelAgainstTheEnv) {
  InstallLinearPredictor();
  EnvParams p = GstParams();
  ASSERT_TRUE(PredictorFor(p).ok());
  p.predict_steps = 3;
  EXPECT_NE(PredictorFor(p).status().message().find("env.predict_steps is 3"), std::string::npos)
      << PredictorFor(p).status();
  p = GstParams();
  p.time_step = 0.1;
  EXPECT_NE(PredictorFor(p).status().message().find("env.time_step"), std::string::npos);
  p = GstParams();
  p.predictor_model = "missing.model";
  EXPECT_EQ(PredictorFor(p).status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(PredictorFor(p).status().message().find("env.predictor_model"), std::string::npos);
  p.predictor_model.clear();
  EXPECT_EQ(PredictorFor(p).status().code(), absl::StatusCode::kInvalidArgument);
  p.predictor = Predictor::kConstVel;  // other predictors need no model
  EXPECT_TRUE(PredictorFor(p).ok());
  EXPECT_EQ(*PredictorFor(p), nullptr);
}

TEST(TrajectoryPredictorTest, ObservationAndRewardUseTheSuppliedPredictions) {
  InstallLinearPredictor();
  const EnvParams p = GstParams();
  CrowdEnv env(p, RewardParams{});
  ASSERT_EQ(env.history_steps(), 4);  // the model's, not EnvParams' default
  const int h = p.human_num, k = p.predict_steps, slot = CrowdEnv::SlotSize(p);
  int checked = 0, intrusions = 0;
  for (uint32_t seed = 1425; seed < 1430; ++seed) {
    env.Reset(seed);
    for (int step = 0; step < 30 && !env.done(); ++step) {
      ASSERT_FALSE(env.awaiting_predictions());
      // The slots hold the predictions relative to the robot, sorted as the
      // current positions are; the predictions follow the recorded history.
      const std::vector<float>& obs = env.observation();
      const int visible = static_cast<int>(obs[9 + h * slot + h]);
      for (int s = 0; s < visible; ++s) {
        const float* dst = &obs[9 + s * slot];
        int i = 0;
        double best = 1e9;
        for (int j = 0; j < h; ++j) {
          const Eigen::Vector2d rel = env.humans()[j].position - env.robot().position;
          const double d = std::hypot(rel.x() - dst[0], rel.y() - dst[1]);
          if (d < best) best = d, i = j;
        }
        ASSERT_LT(best, 1e-4);
        ASSERT_TRUE(env.visible()[i]);
        for (int kk = 0; kk < k; ++kk) {
          const Eigen::Vector2d pred = env.predictions()[i * k + kk] - env.robot().position;
          EXPECT_NEAR(dst[2 + 2 * kk], pred.x(), 1e-5);
          EXPECT_NEAR(dst[3 + 2 * kk], pred.y(), 1e-5);
        }
        ++checked;
      }
      // r_pred reads the same predictions: the earliest predicted intrusion.
      int expected_k = 0;
      for (int i = 0; i < h; ++i) {
        if (!env.visible()[i]) continue;
        for (int kk = 1; kk <= k; ++kk) {
          const double d = (env.predictions()[i * k + kk - 1] - env.robot().position).norm();
          if (d < RewardParams{}.pred_radius && (expected_k == 0 || kk < expected_k)) expected_k = kk;
        }
      }
      intrusions += expected_k > 0;
      ASSERT_EQ(env.Step({0.5, 0.5}).pred_k, expected_k);
    }
  }
  EXPECT_GT(checked, 100);
  EXPECT_GT(intrusions, 0) << "no predicted intrusion: r_pred was not exercised";
}

TEST(TrajectoryPredictorTest, HistoryKeepsTheLastFramesAndForgetsARespawnedHumansPast) {
  InstallLinearPredictor();
  EnvParams p = GstParams();
  p.human_num = 5;
  CrowdEnv env(p, RewardParams{});
  const int t = env.history_steps(), h = p.human_num;
  env.Reset(1426);
  // After reset only the newest frame can be valid.
  for (int f = 0; f + 1 < t; ++f) {
    for (int i = 0; i < h; ++i) EXPECT_EQ(env.history_valid()[f * h + i], 0);
  }
  int respawns = 0;
  std::vector<float> previous = env.history_positions();
  std::vector<int32_t> tracks = env.tracks();
  std::vector<Eigen::Vector2d> positions_after;  // the crowd after the last step
  for (const AgentState& a : env.humans()) positions_after.push_back(a.position);
  for (int step = 0; step < 400; ++step) {
    if (env.done()) break;
    env.Step({0.0, 0.0});
    const std::vector<float>& now = env.history_positions();
    for (int i = 0; i < h; ++i) {
      EXPECT_EQ(env.history_valid()[(t - 1) * h + i], env.visible()[i]);
      if (env.tracks()[i] != tracks[i]) {
        // Respawned at the end of the previous step: a new track whose past
        // is unknown; its first frame is the respawn position.
        ++respawns;
        for (int f = 0; f + 1 < t; ++f) EXPECT_EQ(env.history_valid()[f * h + i], 0);
      } else {
        // Frame T-2 is the crowd as the previous step left it.
        EXPECT_FLOAT_EQ(now[2 * ((t - 2) * h + i)], static_cast<float>(positions_after[i].x()));
      }
    }
    // Shifted by one frame.
    EXPECT_EQ(std::memcmp(now.data(), previous.data() + 2 * h, 2 * h * (t - 1) * sizeof(float)), 0);
    previous = now;
    tracks = env.tracks();
    for (int i = 0; i < h; ++i) positions_after[i] = env.humans()[i].position;
  }
  EXPECT_GT(respawns, 0) << "no human reached its goal: the test did not look at respawns";
}

TEST(TrajectoryPredictorTest, BatchedPredictionsGiveTheBytesOfOneCallPerEnv) {
  auto model = InstallLinearPredictor();
  const EnvParams p = GstParams();
  const int n = 4;
  EnvBatch batch(n, p, RewardParams{});
  // The same envs stepped one by one, each asking the model on its own.
  std::vector<CrowdEnv> alone(n, CrowdEnv(p, RewardParams{}));
  batch.Reset();
  for (int i = 0; i < n; ++i) alone[i].Reset(batch.env(i).seed());
  model->calls = 0;
  model->largest_batch = 0;
  int dones = 0;
  for (int step = 0; step < 250; ++step) {
    std::vector<double> actions(2 * n);
    for (int i = 0; i < n; ++i) {
      actions[2 * i] = std::cos(0.1 * step + i);
      actions[2 * i + 1] = std::sin(0.05 * step);
    }
    batch.Step(actions.data());
    for (int i = 0; i < n; ++i) {
      const StepResult r = alone[i].Step({actions[2 * i], actions[2 * i + 1]});
      ASSERT_EQ(static_cast<float>(r.reward), batch.rewards()[i]) << "step " << step;
      if (r.done) {
        ++dones;
        alone[i].Reset(batch.env(i).seed());
      }
      ASSERT_EQ(std::memcmp(alone[i].observation().data(),
                            batch.observations().data() + i * alone[i].observation().size(),
                            alone[i].observation().size() * sizeof(float)),
                0)
          << "env " << i << " step " << step;
    }
  }
  EXPECT_GT(dones, 0);
  // One batched call per step for the batch; one per env step alone.
  EXPECT_EQ(model->largest_batch, n);
  EXPECT_EQ(model->calls, 250 + 250 * n + dones);
}

TEST(TrajectoryPredictorDeathTest, StepBeforeDeferredPredictionsArriveAborts) {
  InstallLinearPredictor();
  CrowdEnv env(GstParams(), RewardParams{});
  env.set_defer_predictions(true);
  env.Reset(1425);
  EXPECT_TRUE(env.awaiting_predictions());
  EXPECT_DEATH(env.Step({0.0, 0.0}), "SetPredictions");
}

TEST(TrajectoryPredictorTest, WithoutALoaderGstIsRefusedClearly) {
  RegisterPredictorLoader(nullptr);
  const absl::Status s = PredictorFor(GstParams()).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("crowdrl_predictor"), std::string::npos) << s;
}

}  // namespace
}  // namespace crowdrl::env
