#include "env/trajectory_predictor.h"

#include <cmath>
#include <map>
#include <mutex>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace crowdrl::env {
namespace {

struct Registry {
  std::mutex mu;
  PredictorLoader loader;                              // guarded by mu
  std::map<std::string, TrajectoryPredictorPtr> loaded;  // guarded by mu
};

Registry& GetRegistry() {
  static Registry* registry = new Registry();  // never destroyed: used at exit
  return *registry;
}

}  // namespace

void RegisterPredictorLoader(PredictorLoader loader) {
  Registry& r = GetRegistry();
  std::lock_guard<std::mutex> lock(r.mu);
  r.loader = std::move(loader);
  r.loaded.clear();
}

absl::StatusOr<TrajectoryPredictorPtr> LoadTrajectoryPredictor(const std::string& path) {
  Registry& r = GetRegistry();
  std::lock_guard<std::mutex> lock(r.mu);
  if (const auto it = r.loaded.find(path); it != r.loaded.end()) return it->second;
  if (!r.loader) {
    return absl::FailedPreconditionError(absl::StrCat(
        "env.predictor gst: this program has no trajectory-predictor loader (it is not "
        "linked with crowdrl_predictor); cannot load ", path));
  }
  absl::StatusOr<TrajectoryPredictorPtr> model = r.loader(path);
  if (!model.ok()) return model.status();
  if (*model == nullptr) {
    return absl::InternalError(absl::StrCat("the predictor loader returned nothing for ", path));
  }
  r.loaded.emplace(path, *model);
  return model;
}

absl::StatusOr<TrajectoryPredictorPtr> PredictorFor(const EnvParams& params) {
  if (params.predictor != Predictor::kGst) return TrajectoryPredictorPtr();
  if (params.predictor_model.empty()) {
    return absl::InvalidArgumentError(
        "env.predictor_model: empty; env.predictor gst needs a trained model "
        "(crowdrl predictor train, or the shipped models/predictor/gst.pt)");
  }
  absl::StatusOr<TrajectoryPredictorPtr> model = LoadTrajectoryPredictor(params.predictor_model);
  if (!model.ok()) {
    return absl::Status(model.status().code(),
                        absl::StrCat("env.predictor_model: ", model.status().message()));
  }
  const TrajectoryPredictor& m = **model;
  if (m.horizon() != params.predict_steps) {
    return absl::InvalidArgumentError(absl::StrCat(
        "env.predictor_model: ", params.predictor_model, " predicts ", m.horizon(),
        " steps, env.predict_steps is ", params.predict_steps));
  }
  if (std::fabs(m.time_step() - params.time_step) > 1e-9) {
    return absl::InvalidArgumentError(absl::StrCat(
        "env.predictor_model: ", params.predictor_model, " was trained for time steps of ",
        m.time_step(), " s, env.time_step is ", params.time_step));
  }
  return model;
}

}  // namespace crowdrl::env
