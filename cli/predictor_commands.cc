// crowdrl predictor collect / train / eval: the learned trajectory predictor
// of env.predictor "gst" (predictor/, docs/predictor.md).
#include <cstdio>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "cli/commands.h"
#include "cli/flags.h"
#include "cli/output.h"
#include "common/json_writer.h"
#include "common/status_macros.h"
#include "config/env_params.h"
#include "predictor/gst_predictor.h"
#include "predictor/trajectories.h"
#include "predictor/training.h"

namespace crowdrl::cli {
namespace {

// Seeds of the predictor's data, apart from the test (1425 + k), validation
// (425 + k) and training seeds of the policy (env/seeds.h).
constexpr uint32_t kCollectFirstSeed = 3000000;
constexpr uint32_t kEvalFirstSeed = 4000000;
constexpr int kMaxEpisodes = 1000000;

absl::StatusOr<predictor::CollectOptions> CollectOptionsFromFlags(const CommandContext& context,
                                                                  uint32_t default_seed) {
  std::vector<std::string> extra;
  CROWDRL_ASSIGN_OR_RETURN(std::vector<int> counts, HumanCounts());
  if (counts.size() > 1) {
    return absl::InvalidArgumentError("--humans: one crowd size per trajectory file");
  }
  if (!counts.empty()) extra.push_back(absl::StrCat("env.human_num=", counts[0]));
  // The data does not depend on the policy's predictor; a gst config must
  // not need its own model to collect the data that trains it.
  extra.push_back("env.predictor=const_vel");
  CROWDRL_ASSIGN_OR_RETURN(const v1::RunConfig config, ResolveRunConfig(context, extra));
  predictor::CollectOptions options;
  options.env = ToEnvParams(config.env());
  options.robot = absl::GetFlag(FLAGS_robot_policy).empty() ? "orca"
                                                            : absl::GetFlag(FLAGS_robot_policy);
  const int64_t first = absl::GetFlag(FLAGS_first_seed);
  if (first > 4000000000LL) return absl::InvalidArgumentError("--first_seed too large");
  options.first_seed = first >= 0 ? static_cast<uint32_t>(first) : default_seed;
  options.episodes = absl::GetFlag(FLAGS_episodes);
  if (options.episodes < 1 || options.episodes > kMaxEpisodes) {
    return absl::InvalidArgumentError(
        absl::StrCat("--episodes must be in [1, ", kMaxEpisodes, "], got ", options.episodes));
  }
  options.progress = [](int done, int total) {
    if (done == total || done % 100 == 0) {
      std::fprintf(stderr, "\rcrowdrl predictor: %d/%d episodes", done, total);
      if (done == total) std::fputc('\n', stderr);
    }
  };
  return options;
}

}  // namespace

absl::Status RunPredictorCollect(const CommandContext& context) {
  const std::string out = absl::GetFlag(FLAGS_out);
  if (out.empty()) return absl::InvalidArgumentError("--out: the trajectory file to write");
  CROWDRL_ASSIGN_OR_RETURN(predictor::CollectOptions options,
                           CollectOptionsFromFlags(context, kCollectFirstSeed));
  CROWDRL_ASSIGN_OR_RETURN(const predictor::TrajectoryData data,
                           predictor::CollectTrajectories(options));
  CROWDRL_RETURN_IF_ERROR(predictor::SaveTrajectories(out, data));
  std::printf("%s: %d episodes, %lld frames of %d humans (%s)\n", out.c_str(), data.episodes(),
              static_cast<long long>(data.frames()), data.humans, data.origin.c_str());
  return absl::OkStatus();
}

absl::Status RunPredictorTrain(const CommandContext& context) {
  (void)context;
  predictor::TrainOptions options;
  options.data = absl::GetFlag(FLAGS_input);
  options.out = absl::GetFlag(FLAGS_out);
  if (options.data.empty()) return absl::InvalidArgumentError("--input: a trajectory file");
  if (options.out.empty()) return absl::InvalidArgumentError("--out: the run directory");
  const int64_t steps = absl::GetFlag(FLAGS_steps);
  if (steps > 0) options.steps = steps;
  options.dims.history = absl::GetFlag(FLAGS_history);
  if (options.dims.history < 2 || options.dims.history > 64) {
    return absl::InvalidArgumentError(
        absl::StrCat("--history must be in [2, 64], got ", options.dims.history));
  }
  options.seed = absl::GetFlag(FLAGS_seed);
  options.resume = absl::GetFlag(FLAGS_resume);
  options.progress = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  CROWDRL_ASSIGN_OR_RETURN(const predictor::TrainResult result, predictor::TrainGst(options));
  std::printf("%s: best validation ADE %.4f m at step %lld of %lld\n", result.model_path.c_str(),
              result.best_ade, static_cast<long long>(result.best_step),
              static_cast<long long>(result.steps));
  return absl::OkStatus();
}

absl::Status RunPredictorEval(const CommandContext& context) {
  const std::string model_path = absl::GetFlag(FLAGS_model);
  if (model_path.empty()) return absl::InvalidArgumentError("--model: a predictor model file");
  CROWDRL_ASSIGN_OR_RETURN(auto loaded, predictor::LoadGstModel(model_path));
  predictor::GstNet& net = loaded.first;
  const predictor::GstModelInfo& info = loaded.second;
  CROWDRL_ASSIGN_OR_RETURN(predictor::CollectOptions options,
                           CollectOptionsFromFlags(context, kEvalFirstSeed));
  if (options.env.time_step != info.time_step) {
    return absl::InvalidArgumentError(absl::StrCat(
        model_path, " was trained for time steps of ", info.time_step, " s, env.time_step is ",
        options.env.time_step));
  }
  options.env.predict_steps = info.dims.horizon;
  options.record_predictions = true;
  CROWDRL_ASSIGN_OR_RETURN(const predictor::TrajectoryData data,
                           predictor::CollectTrajectories(options));
  std::vector<predictor::PredictionErrors> rows = {
      predictor::EvaluateGst(net, data, 0, data.episodes())};
  for (const auto& r : predictor::EvaluateRecorded(data, info.dims.horizon, 0, data.episodes())) {
    rows.push_back(r);
  }
  std::printf("%d held-out episodes (seeds %u..%u), %d humans, robot %s; %d-step horizon\n\n"
              "| predictor | samples | ADE (m) | FDE (m) |\n|---|---|---|---|\n",
              data.episodes(), options.first_seed, options.first_seed + data.episodes() - 1,
              data.humans, options.robot.c_str(), info.dims.horizon);
  JsonWriter json;
  json.BeginObject()
      .Field("model", model_path)
      .Field("first_seed", static_cast<long long>(options.first_seed))
      .Field("episodes", data.episodes())
      .Field("humans", data.humans)
      .Field("horizon", info.dims.horizon)
      .Key("predictors")
      .BeginArray();
  for (const predictor::PredictionErrors& r : rows) {
    std::printf("| %s | %lld | %.4f | %.4f |\n", r.predictor.c_str(),
                static_cast<long long>(r.samples), r.ade, r.fde);
    json.BeginObject()
        .Field("predictor", r.predictor)
        .Field("samples", static_cast<long long>(r.samples))
        .Field("ade", r.ade)
        .Field("fde", r.fde)
        .EndObject();
  }
  json.EndArray().EndObject();
  const std::string out = absl::GetFlag(FLAGS_out);
  if (!out.empty()) CROWDRL_RETURN_IF_ERROR(WriteText(out, json.str() + "\n"));
  return absl::OkStatus();
}

}  // namespace crowdrl::cli
