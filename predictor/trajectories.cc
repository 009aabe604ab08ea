#include "predictor/trajectories.h"

#include <algorithm>
#include <memory>

#include "absl/strings/str_cat.h"
#include "env/crowd_env.h"
#include "env/robot_policy.h"
#include "predictor/gst_predictor.h"

namespace crowdrl::predictor {
namespace {

constexpr char kFormat[] = "crowdrl-trajectories";
constexpr int64_t kVersion = 1;

template <typename T>
torch::Tensor ToTensor(const std::vector<T>& v, torch::ScalarType type) {
  return torch::from_blob(const_cast<T*>(v.data()), {static_cast<int64_t>(v.size())}, type)
      .clone();
}

template <typename T>
bool FromTensor(const c10::IValue& value, torch::ScalarType type, std::vector<T>* out) {
  if (!value.isTensor()) return false;
  const torch::Tensor t = value.toTensor();
  if (t.scalar_type() != type || t.dim() != 1) return false;
  const torch::Tensor c = t.contiguous();
  out->assign(c.data_ptr<T>(), c.data_ptr<T>() + c.numel());
  return true;
}

void AppendFrame(const env::CrowdEnv& env, bool record_predictions, TrajectoryData* data) {
  const int h = env.params().human_num;
  const int t = env.history_steps();
  const std::vector<float>& hist = env.history_positions();
  const std::vector<uint8_t>& valid = env.history_valid();
  data->positions.insert(data->positions.end(), hist.end() - 2 * h, hist.end());
  data->visible.insert(data->visible.end(), valid.begin() + (t - 1) * h, valid.end());
  data->tracks.insert(data->tracks.end(), env.tracks().begin(), env.tracks().end());
  if (!record_predictions) return;
  for (const auto* source : {&env.predictions(), &env.truth_future()}) {
    std::vector<float>& out = source == &env.predictions() ? data->const_vel : data->truth;
    for (const Eigen::Vector2d& p : *source) {
      out.push_back(static_cast<float>(p.x()));
      out.push_back(static_cast<float>(p.y()));
    }
  }
}

}  // namespace

int64_t TrajectoryData::EpisodeEnd(int e) const {
  return e + 1 < episodes() ? episode_starts[e + 1] : frames();
}

absl::StatusOr<TrajectoryData> CollectTrajectories(const CollectOptions& options) {
  if (options.episodes < 1) return absl::InvalidArgumentError("--episodes must be >= 1");
  if (options.env.human_num < 1) return absl::InvalidArgumentError("needs at least one human");
  absl::StatusOr<std::unique_ptr<env::RobotPolicy>> policy =
      env::MakeRobotPolicy(options.robot);
  if (!policy.ok()) return policy.status();
  env::EnvParams params = options.env;
  // The dynamics do not depend on the predictor (humans never see the
  // robot); const_vel and the truth roll-out give the baselines' predictions.
  params.predictor = options.record_predictions ? env::Predictor::kConstVel : env::Predictor::kNone;
  params.intrusion_metrics = options.record_predictions;
  params.predictor_model.clear();
  env::CrowdEnv env(params, env::RewardParams{});
  TrajectoryData data;
  data.humans = params.human_num;
  data.horizon = options.record_predictions ? params.predict_steps : 0;
  data.time_step = params.time_step;
  data.origin = absl::StrCat("crowdrl predictor collect: ", options.episodes, " episodes from seed ",
                             options.first_seed, ", ", params.human_num, " humans, robot ",
                             options.robot);
  const int max_steps = static_cast<int>(std::ceil(params.time_limit / params.time_step)) + 1;
  for (int e = 0; e < options.episodes; ++e) {
    env.Reset(options.first_seed + static_cast<uint32_t>(e));
    (*policy)->Reset(env);
    data.episode_starts.push_back(data.frames());
    AppendFrame(env, options.record_predictions, &data);
    for (int step = 0; step < max_steps && !env.done(); ++step) {
      env.Step((*policy)->Act(env));
      AppendFrame(env, options.record_predictions, &data);
    }
    if (options.progress) options.progress(e + 1, options.episodes);
  }
  return data;
}

absl::Status SaveTrajectories(const std::string& path, const TrajectoryData& data) {
  torch::serialize::OutputArchive archive;
  archive.write("format", c10::IValue(std::string(kFormat)));
  archive.write("version", c10::IValue(kVersion));
  archive.write("humans", c10::IValue(int64_t{data.humans}));
  archive.write("horizon", c10::IValue(int64_t{data.horizon}));
  archive.write("time_step", c10::IValue(data.time_step));
  archive.write("origin", c10::IValue(data.origin));
  archive.write("positions", ToTensor(data.positions, torch::kFloat));
  archive.write("visible", ToTensor(data.visible, torch::kUInt8));
  archive.write("tracks", ToTensor(data.tracks, torch::kInt));
  archive.write("episode_starts", ToTensor(data.episode_starts, torch::kLong));
  archive.write("const_vel", ToTensor(data.const_vel, torch::kFloat));
  archive.write("truth", ToTensor(data.truth, torch::kFloat));
  return SaveArchive(archive, path);
}

absl::StatusOr<TrajectoryData> LoadTrajectories(const std::string& path) {
  torch::serialize::InputArchive archive;
  if (absl::Status s = LoadArchive(path, "trajectory", "`crowdrl predictor collect`", &archive);
      !s.ok()) {
    return s;
  }
  c10::IValue format, version, humans, horizon, time_step, origin, value;
  if (!archive.try_read("format", format) || !format.isString() ||
      format.toStringRef() != kFormat) {
    return absl::DataLossError(absl::StrCat(
        path, " is not a crowdrl trajectory file (written by `crowdrl predictor collect`)"));
  }
  if (!archive.try_read("version", version) || !version.isInt() || version.toInt() != kVersion) {
    return absl::DataLossError(absl::StrCat(path, ": unknown trajectory file version"));
  }
  TrajectoryData data;
  bool ok = archive.try_read("humans", humans) && humans.isInt() &&
            archive.try_read("horizon", horizon) && horizon.isInt() &&
            archive.try_read("time_step", time_step) && time_step.isDouble();
  if (ok) {
    data.humans = static_cast<int>(humans.toInt());
    data.horizon = static_cast<int>(horizon.toInt());
    data.time_step = time_step.toDouble();
    if (archive.try_read("origin", origin) && origin.isString()) data.origin = origin.toStringRef();
  }
  const auto read = [&](const char* key, torch::ScalarType type, auto* out) {
    return archive.try_read(key, value) && FromTensor(value, type, out);
  };
  ok = ok && read("positions", torch::kFloat, &data.positions) &&
       read("visible", torch::kUInt8, &data.visible) && read("tracks", torch::kInt, &data.tracks) &&
       read("episode_starts", torch::kLong, &data.episode_starts) &&
       read("const_vel", torch::kFloat, &data.const_vel) &&
       read("truth", torch::kFloat, &data.truth);
  const int64_t h = data.humans;
  const int64_t f = h > 0 ? static_cast<int64_t>(data.visible.size()) / h : 0;
  ok = ok && h >= 1 && h <= 1000 && data.horizon >= 0 && data.horizon <= 100 &&
       data.time_step > 0 && static_cast<int64_t>(data.visible.size()) == f * h &&
       static_cast<int64_t>(data.positions.size()) == 2 * f * h &&
       static_cast<int64_t>(data.tracks.size()) == f * h && !data.episode_starts.empty() &&
       data.episode_starts.front() == 0 &&
       std::is_sorted(data.episode_starts.begin(), data.episode_starts.end()) &&
       data.episode_starts.back() < f;
  const size_t predictions = static_cast<size_t>(f * h * data.horizon * 2);
  ok = ok && (data.horizon == 0 ? data.const_vel.empty() && data.truth.empty()
                                : data.const_vel.size() == predictions &&
                                      data.truth.size() == predictions);
  if (!ok) return absl::DataLossError(absl::StrCat(path, ": inconsistent trajectory file"));
  return data;
}

std::vector<int64_t> WindowFrames(const TrajectoryData& data, int first_episode,
                                  int end_episode) {
  std::vector<int64_t> frames;
  const int h = data.humans;
  for (int e = std::max(0, first_episode); e < std::min(end_episode, data.episodes()); ++e) {
    const int64_t end = data.EpisodeEnd(e);
    for (int64_t f = data.episode_starts[e]; f + 1 < end; ++f) {
      bool any = false;
      for (int i = 0; i < h && !any; ++i) {
        any = data.visible[f * h + i] && data.tracks[(f + 1) * h + i] == data.tracks[f * h + i];
      }
      if (any) frames.push_back(f);
    }
  }
  return frames;
}

Windows MakeWindows(const TrajectoryData& data, const std::vector<int64_t>& frames, int history,
                    int horizon) {
  const int64_t b = static_cast<int64_t>(frames.size()), n = data.humans;
  Windows w;
  int64_t h = 1;
  for (const int64_t f : frames) {
    int64_t seen = 0;
    for (int64_t i = 0; i < n; ++i) seen += data.visible[f * n + i];
    h = std::max(h, seen);
  }
  w.human.assign(b * h, -1);
  w.positions = torch::zeros({b, history, h, 2});
  w.valid = torch::zeros({b, history, h});
  w.target = torch::zeros({b, horizon, h, 2});
  w.target_mask = torch::zeros({b, horizon, h});
  w.future = torch::zeros({b, horizon, h, 2});
  float* pos = w.positions.data_ptr<float>();
  float* valid = w.valid.data_ptr<float>();
  float* target = w.target.data_ptr<float>();
  float* mask = w.target_mask.data_ptr<float>();
  float* future = w.future.data_ptr<float>();
  for (int64_t s = 0; s < b; ++s) {
    const int64_t f = frames[s];
    const int e = static_cast<int>(
        std::upper_bound(data.episode_starts.begin(), data.episode_starts.end(), f) -
        data.episode_starts.begin() - 1);
    const int64_t start = data.episode_starts[e], end = data.EpisodeEnd(e);
    int64_t j = 0;  // column of the window
    for (int64_t i = 0; i < n; ++i) {
      if (!data.visible[f * n + i]) continue;
      w.human[s * h + j] = static_cast<int32_t>(i);
      const int32_t track = data.tracks[f * n + i];
      for (int t = 0; t < history; ++t) {
        const int64_t g = f - (history - 1 - t);
        if (g < start || !data.visible[g * n + i] || data.tracks[g * n + i] != track) continue;
        const int64_t at = (s * history + t) * h + j;
        valid[at] = 1.0f;
        pos[2 * at] = data.positions[2 * (g * n + i)];
        pos[2 * at + 1] = data.positions[2 * (g * n + i) + 1];
      }
      // Targets while the track goes on inside the episode.
      for (int k = 0; k < horizon; ++k) {
        const int64_t g = f + 1 + k;
        if (g >= end || data.tracks[g * n + i] != track) break;
        const int64_t at = (s * horizon + k) * h + j;
        mask[at] = 1.0f;
        const float* now = &data.positions[2 * (g * n + i)];
        const float* before = &data.positions[2 * ((g - 1) * n + i)];
        target[2 * at] = now[0] - before[0];
        target[2 * at + 1] = now[1] - before[1];
        future[2 * at] = now[0];
        future[2 * at + 1] = now[1];
      }
      ++j;
    }
  }
  return w;
}

}  // namespace crowdrl::predictor
