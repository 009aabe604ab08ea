// CrowdEnv's observation: the layout (robot node, human slots, mask), what
// the robot sees each step, the observed history a learned predictor reads,
// the predicted positions written into the slots, and the first predicted
// intrusion r_pred looks for. The dynamics are in crowd_env.cc.
#include "env/crowd_env.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "env/check.h"

namespace crowdrl::env {
namespace {

constexpr int kRobotNodeSize = 7;
constexpr int kRobotVelSize = 2;
constexpr float kFarAway = 15.0f;  // CrowdNav++'s value for hidden humans
constexpr double kNeverSeenRadius = 0.3;

}  // namespace

int CrowdEnv::SlotSize(const EnvParams& params) {
  return params.predictor == Predictor::kNone ? 2
                                              : 2 * (params.predict_steps + 1);
}

int CrowdEnv::ObservationSize(const EnvParams& params) {
  return kRobotNodeSize + kRobotVelSize +
         params.human_num * (SlotSize(params) + 1) + 1;
}

void CrowdEnv::BuildObservation(bool reset) {
  const int n = static_cast<int>(humans_.size());
  const int h = params_.human_num;
  const int steps = params_.predict_steps;
  const double dt = params_.time_step;

  // Visibility: 360 degree field of view, surface distance <= sensor range.
  for (int i = 0; i < n; ++i) {
    const double dist = (humans_[i].position - robot_.position).norm();
    visible_[i] = dist <= params_.robot.sensor_range + humans_[i].radius +
                              robot_.radius;
  }
  PushHistoryFrame();

  // Predictions use the belief velocity of the previous observation
  // (const_vel) or the true crowd rolled forward (truth); the belief is
  // updated afterwards, as CrowdNav++ does.
  if (params_.predictor == Predictor::kConstVel) {
    for (int i = 0; i < n; ++i) {
      if (!visible_[i]) continue;
      for (int k = 1; k <= steps; ++k) {
        predictions_[i * steps + k - 1] =
            humans_[i].position + (k * dt) * belief_[i].velocity;
      }
    }
  }
  const bool need_truth = params_.predictor == Predictor::kTruth ||
                          params_.intrusion_metrics;
  if (need_truth) RollOutTruth(&truth_future_);
  if (params_.predictor == Predictor::kTruth) predictions_ = truth_future_;
  if (params_.predictor == Predictor::kGst) {
    // Until the model answers, a pending slot holds the current position.
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k < steps; ++k) predictions_[i * steps + k] = humans_[i].position;
    }
    awaiting_predictions_ = true;
  }

  for (int i = 0; i < n; ++i) {
    BeliefState& b = belief_[i];
    if (visible_[i]) {
      b = {humans_[i].position, humans_[i].velocity, humans_[i].radius};
    } else if (reset) {
      b = {Eigen::Vector2d(kFarAway, kFarAway), Eigen::Vector2d::Zero(),
           kNeverSeenRadius};
    } else {
      b.position += b.velocity * dt;
    }
  }

  WriteObservation();
  if (awaiting_predictions_ && !defer_predictions_) {
    predictor_->Predict(1, h, history_pos_.data(), history_valid_.data(),
                        predict_scratch_.data());
    SetPredictions(predict_scratch_.data());
  }
}

void CrowdEnv::PushHistoryFrame() {
  const int h = params_.human_num;
  const size_t frame = static_cast<size_t>(h);
  // Oldest frame out, the rest one place earlier.
  std::copy(history_pos_.begin() + 2 * frame, history_pos_.end(), history_pos_.begin());
  std::copy(history_valid_.begin() + frame, history_valid_.end(), history_valid_.begin());
  float* pos = history_pos_.data() + (history_steps_ - 1) * 2 * frame;
  uint8_t* valid = history_valid_.data() + (history_steps_ - 1) * frame;
  for (int i = 0; i < h; ++i) {
    if (track_broken_[i]) {  // a respawned human: its past is someone else's
      for (int t = 0; t < history_steps_ - 1; ++t) history_valid_[t * frame + i] = 0;
      track_broken_[i] = 0;
      tracks_[i] += 1;
    }
    pos[2 * i] = static_cast<float>(humans_[i].position.x());
    pos[2 * i + 1] = static_cast<float>(humans_[i].position.y());
    valid[i] = visible_[i];
  }
}

void CrowdEnv::SetPredictions(const float* absolute) {
  CROWDRL_CHECK(params_.predictor == Predictor::kGst,
                "SetPredictions needs env.predictor gst");
  const int n = static_cast<int>(humans_.size());
  const int steps = params_.predict_steps;
  for (int i = 0; i < n; ++i) {
    if (!visible_[i]) continue;
    for (int k = 0; k < steps; ++k) {
      const float* p = absolute + 2 * (i * steps + k);
      predictions_[i * steps + k] = {static_cast<double>(p[0]), static_cast<double>(p[1])};
    }
  }
  awaiting_predictions_ = false;
  // Only the predicted numbers of each slot: the rest of the observation is
  // the state at observation time (respawns after it have moved humans).
  const int slot = SlotSize(params_);
  const int h = params_.human_num;
  float* slots = observation_.data() + kRobotNodeSize + kRobotVelSize;
  for (size_t s = 0; s < order_.size() && static_cast<int>(s) < h; ++s) {
    WritePredictedSlot(order_[s], slots + s * slot);
  }
}

void CrowdEnv::WritePredictedSlot(int i, float* dst) const {
  const int steps = params_.predict_steps;
  for (int k = 0; k < steps; ++k) {
    const Eigen::Vector2d p = predictions_[i * steps + k] - robot_.position;
    dst[2 + 2 * k] = static_cast<float>(p.x());
    dst[3 + 2 * k] = static_cast<float>(p.y());
  }
}

void CrowdEnv::WriteObservation() {
  const int n = static_cast<int>(humans_.size());
  const int h = params_.human_num;
  int num_visible = 0;
  for (int i = 0; i < n; ++i) num_visible += visible_[i];

  // Write the flat observation.
  float* out = observation_.data();
  *out++ = static_cast<float>(robot_.position.x());
  *out++ = static_cast<float>(robot_.position.y());
  *out++ = static_cast<float>(robot_.radius);
  *out++ = static_cast<float>(robot_.goal.x());
  *out++ = static_cast<float>(robot_.goal.y());
  *out++ = static_cast<float>(robot_.v_pref);
  *out++ = static_cast<float>(M_PI / 2.0);  // holonomic: theta stays pi/2
  *out++ = static_cast<float>(robot_.velocity.x());
  *out++ = static_cast<float>(robot_.velocity.y());

  order_.clear();
  for (int i = 0; i < n; ++i) {
    if (visible_[i]) order_.push_back(i);
  }
  std::stable_sort(order_.begin(), order_.end(), [&](int a, int b) {
    return (humans_[a].position - robot_.position).norm() <
           (humans_[b].position - robot_.position).norm();
  });
  const int slot = SlotSize(params_);
  float* slots = out;
  std::fill(slots, slots + h * slot, kFarAway);
  for (size_t s = 0; s < order_.size(); ++s) {
    const int i = order_[s];
    float* dst = slots + s * slot;
    const Eigen::Vector2d rel = humans_[i].position - robot_.position;
    dst[0] = static_cast<float>(rel.x());
    dst[1] = static_cast<float>(rel.y());
    if (params_.predictor != Predictor::kNone) WritePredictedSlot(i, dst);
  }
  float* mask = slots + h * slot;
  for (int s = 0; s < h; ++s) mask[s] = s < num_visible ? 1.0f : 0.0f;
  mask[h] = static_cast<float>(num_visible);
}

int CrowdEnv::FirstIntrusion(const std::vector<Eigen::Vector2d>& future,
                             double* min_dist) const {
  const int n = static_cast<int>(humans_.size());
  const int steps = params_.predict_steps;
  int first = 0;
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    if (!visible_[i]) continue;
    for (int k = 1; k <= steps; ++k) {
      const double d = (future[i * steps + k - 1] - robot_.position).norm();
      if (d < reward_.pred_radius) {
        if (first == 0 || k < first) first = k;
        best = std::min(best, d);
      }
    }
  }
  if (min_dist != nullptr) *min_dist = best;
  return first;
}

}  // namespace crowdrl::env
