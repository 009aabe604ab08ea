// The seam between the simulator and a learned trajectory predictor
// (env.predictor "gst"). env/ stays free of LibTorch: it keeps each human's
// last T observed positions (CrowdEnv::history()) and accepts predictions
// made elsewhere (CrowdEnv::SetPredictions); the model lives in predictor/
// and registers a loader here, so that every place that builds a CrowdEnv
// from a config (actors, eval, render, bench) gets the predictor without
// being told about it.
//
// Batched form, B envs of H humans each (floats, row-major):
//   positions [B][T][H][2]  absolute observed positions (m), oldest first;
//   valid     [B][T][H]     1 = human h was seen at that frame, on the same
//                           track as at the newest frame (a respawned human
//                           starts a new track), 0 = unknown;
//   out       [B][H][K][2]  absolute predicted positions at t+1..t+K (m);
//                           only humans valid at the newest frame are read.
#ifndef CROWDRL_ENV_TRAJECTORY_PREDICTOR_H_
#define CROWDRL_ENV_TRAJECTORY_PREDICTOR_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "env/params.h"

namespace crowdrl::env {

class TrajectoryPredictor {
 public:
  virtual ~TrajectoryPredictor() = default;
  virtual int history_steps() const = 0;  // T, frames read per human
  virtual int horizon() const = 0;        // K, future positions written
  virtual double time_step() const = 0;   // s, the frame interval it was trained for
  // Thread-safe: one model serves every env of a process.
  virtual void Predict(int batch, int humans, const float* positions,
                       const uint8_t* valid, float* out) const = 0;
};

using TrajectoryPredictorPtr = std::shared_ptr<const TrajectoryPredictor>;
using PredictorLoader =
    std::function<absl::StatusOr<TrajectoryPredictorPtr>(const std::string& path)>;

// Installs the loader LoadTrajectoryPredictor uses (the predictor library
// does this at start-up; a later call replaces it).
void RegisterPredictorLoader(PredictorLoader loader);

// The model at `path`, loaded once per process and shared. FAILED_PRECONDITION
// when no loader is registered (a binary without the predictor library);
// otherwise the loader's error (missing file, foreign file, ...).
absl::StatusOr<TrajectoryPredictorPtr> LoadTrajectoryPredictor(const std::string& path);

// For params.predictor kGst: the model of params.predictor_model, checked
// against the env (horizon = predict_steps, time_step); errors name the
// field. Other predictors: nullptr.
absl::StatusOr<TrajectoryPredictorPtr> PredictorFor(const EnvParams& params);

}  // namespace crowdrl::env

#endif  // CROWDRL_ENV_TRAJECTORY_PREDICTOR_H_
