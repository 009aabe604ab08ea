// A trained GstNet as an env::TrajectoryPredictor, and its file format.
//
// Model file (LibTorch archive): "format" = "crowdrl-gst-predictor",
// "version", the GstDims and time step it was trained for, a free-text
// "origin" (data and steps), then the weights as policy/weights.h writes
// them (names and shapes checked before anything is copied). Predict runs
// the deterministic mode (arg-max edges, Gaussian means) through
// GstInference, the fused forward of predictor/gst_inference.h.
#ifndef CROWDRL_PREDICTOR_GST_PREDICTOR_H_
#define CROWDRL_PREDICTOR_GST_PREDICTOR_H_

#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "env/trajectory_predictor.h"
#include "predictor/gst_inference.h"
#include "predictor/gst_model.h"

namespace crowdrl::predictor {

struct GstModelInfo {
  GstDims dims;
  double time_step = 0.25;  // s
  std::string origin;
};

// An archive written whole or not at all (WriteFileAtomically); the three
// files of predictor/ (models, trajectories, training checkpoints) use it.
absl::Status SaveArchive(torch::serialize::OutputArchive& archive, const std::string& path);

// Its counterpart: NOT_FOUND "no <what> file PATH", DATA_LOSS when PATH is
// not a LibTorch archive (naming the command that writes such files).
absl::Status LoadArchive(const std::string& path, const std::string& what,
                         const std::string& written_by,
                         torch::serialize::InputArchive* archive);

absl::Status SaveGstModel(const std::string& path, GstNet& net, const GstModelInfo& info);
// NOT_FOUND (no file), DATA_LOSS (not a LibTorch archive), INVALID_ARGUMENT
// (another kind of file, another version, weights of other shapes).
absl::StatusOr<std::pair<GstNet, GstModelInfo>> LoadGstModel(const std::string& path);

class GstPredictor final : public env::TrajectoryPredictor {
 public:
  GstPredictor(GstNet net, GstModelInfo info);
  int history_steps() const override { return info_.dims.history; }
  int horizon() const override { return info_.dims.horizon; }
  double time_step() const override { return info_.time_step; }
  void Predict(int batch, int humans, const float* positions, const uint8_t* valid,
               float* out) const override;
  const GstModelInfo& info() const { return info_; }

 private:
  GstModelInfo info_;
  GstInference inference_;  // a copy of the network's weights
};

// Installs LoadGstModel as env's predictor loader (idempotent). Every
// program that may run env.predictor gst calls it at start-up.
void RegisterGstPredictorLoader();

}  // namespace crowdrl::predictor

#endif  // CROWDRL_PREDICTOR_GST_PREDICTOR_H_
