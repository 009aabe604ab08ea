// Training and evaluating the GST predictor on recorded trajectories
// (predictor/trajectories.h).
//
// Training: Adam on the Gaussian negative log-likelihood of the true
// displacements (minibatches of windows drawn with a seeded generator),
// gradients clipped at norm 10 and the Gumbel temperature annealed
// exponentially from tau_start to tau_end, as CrowdNav++'s GST training does.
// The last episodes of the data (validation_fraction) are held out; every
// eval_every steps the model's ADE on them decides which weights are kept as
// OUT/gst.pt (the best so far). OUT/checkpoint.pt (weights, optimizer, step,
// best) makes the run resumable: the same options continue it to the same
// bytes as an uninterrupted run. OUT/train.csv has one row per evaluation.
#ifndef CROWDRL_PREDICTOR_TRAINING_H_
#define CROWDRL_PREDICTOR_TRAINING_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "predictor/gst_model.h"
#include "predictor/trajectories.h"

namespace crowdrl::predictor {

struct TrainOptions {
  std::string data;  // a `crowdrl predictor collect` file
  std::string out;   // run directory
  GstDims dims;
  int64_t steps = 20000;
  int batch = 32;  // windows per minibatch
  double lr = 1e-3;
  double tau_start = 0.5, tau_end = 0.05;
  double validation_fraction = 0.1;
  int eval_every = 500;
  int max_eval_windows = 2000;
  uint64_t seed = 1;
  bool resume = false;
  // > 0: end after this step (at an evaluation, so checkpointed), as an
  // interruption would; --resume with the same options continues the run.
  int64_t stop_after = 0;
  // One line per evaluation (and at the end).
  std::function<void(const std::string&)> progress;
};

struct TrainResult {
  int64_t steps = 0;
  double best_ade = 0.0;  // m, on the held-out episodes
  int64_t best_step = 0;
  std::string model_path;  // OUT/gst.pt
};

absl::StatusOr<TrainResult> TrainGst(const TrainOptions& options);

// Displacement errors over the windows whose K future positions all exist
// (same track, inside the episode), of the humans seen at the window's frame.
struct PredictionErrors {
  std::string predictor;
  int64_t samples = 0;
  double ade = 0.0;  // m, mean over the K steps
  double fde = 0.0;  // m, at step K
};

// Errors of `net` (deterministic mode) on episodes [first_episode,
// end_episode) of `data`, in minibatches of `batch` windows.
PredictionErrors EvaluateGst(GstNet& net, const TrajectoryData& data, int first_episode,
                             int end_episode, int batch = 256, int64_t max_windows = -1);
// The recorded const_vel and truth predictions (data.horizon > 0) on the
// same windows.
std::vector<PredictionErrors> EvaluateRecorded(const TrajectoryData& data, int horizon,
                                               int first_episode, int end_episode,
                                               int64_t max_windows = -1);

}  // namespace crowdrl::predictor

#endif  // CROWDRL_PREDICTOR_TRAINING_H_
