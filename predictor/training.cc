#include "predictor/training.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "policy/weights.h"
#include "predictor/gst_predictor.h"

namespace crowdrl::predictor {
namespace {

constexpr char kCheckpointFormat[] = "crowdrl-gst-training";
constexpr double kMaxGradNorm = 10.0;

// Evenly spaced subset of at most `max` frames (all when max < 0).
std::vector<int64_t> Subsample(const std::vector<int64_t>& frames, int64_t max) {
  if (max < 0 || static_cast<int64_t>(frames.size()) <= max) return frames;
  std::vector<int64_t> out;
  out.reserve(max);
  for (int64_t i = 0; i < max; ++i) out.push_back(frames[i * frames.size() / max]);
  return out;
}

// Humans seen at the window's frame whose K future positions all exist.
torch::Tensor FullHorizon(const Windows& w) {
  return w.valid.select(1, w.valid.size(1) - 1) * std::get<0>(w.target_mask.min(1));
}

struct ErrorSum {
  double ade = 0.0, fde = 0.0, samples = 0.0;
  void Add(const torch::Tensor& predicted, const Windows& w) {
    const torch::Tensor full = FullHorizon(w);                  // [B, H]
    const torch::Tensor err = (predicted - w.future).norm(2, -1);  // [B, K, H]
    ade += (err.mean(1) * full).sum().item<double>();
    fde += (err.select(1, err.size(1) - 1) * full).sum().item<double>();
    samples += full.sum().item<double>();
  }
  PredictionErrors Result(const std::string& name) const {
    PredictionErrors e;
    e.predictor = name;
    e.samples = static_cast<int64_t>(samples);
    e.ade = samples > 0 ? ade / samples : std::numeric_limits<double>::quiet_NaN();
    e.fde = samples > 0 ? fde / samples : std::numeric_limits<double>::quiet_NaN();
    return e;
  }
};

template <typename Fn>
void ForEachBatch(const std::vector<int64_t>& frames, int batch, Fn fn) {
  for (size_t begin = 0; begin < frames.size(); begin += batch) {
    const size_t end = std::min(frames.size(), begin + batch);
    fn(std::vector<int64_t>(frames.begin() + begin, frames.begin() + end));
  }
}

absl::Status SaveCheckpoint(const std::string& path, GstNet& net, torch::optim::Adam& adam,
                            int64_t step, double best_ade, int64_t best_step) {
  torch::serialize::OutputArchive archive;
  archive.write("format", c10::IValue(std::string(kCheckpointFormat)));
  archive.write("step", c10::IValue(step));
  archive.write("best_ade", c10::IValue(best_ade));
  archive.write("best_step", c10::IValue(best_step));
  torch::serialize::OutputArchive weights, optimizer;
  policy::WriteModuleWeights(weights, *net);
  archive.write("weights", weights);
  adam.save(optimizer);
  archive.write("optimizer", optimizer);
  return SaveArchive(archive, path);
}

absl::Status LoadCheckpoint(const std::string& path, GstNet& net, torch::optim::Adam& adam,
                            int64_t* step, double* best_ade, int64_t* best_step) {
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(path);
    c10::IValue format, s, b, bs;
    if (!archive.try_read("format", format) || !format.isString() ||
        format.toStringRef() != kCheckpointFormat || !archive.try_read("step", s) ||
        !s.isInt() || !archive.try_read("best_ade", b) || !b.isDouble() ||
        !archive.try_read("best_step", bs) || !bs.isInt()) {
      return absl::DataLossError(absl::StrCat(path, " is not a predictor training checkpoint"));
    }
    torch::serialize::InputArchive weights, optimizer;
    if (!archive.try_read("weights", weights) || !archive.try_read("optimizer", optimizer)) {
      return absl::DataLossError(absl::StrCat(path, " has no weights or optimizer state"));
    }
    if (absl::Status st = policy::ReadModuleWeights(path, weights, *net); !st.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(
          st.message(), " (resume with the dims the run started with)"));
    }
    adam.load(optimizer);
    *step = s.toInt();
    *best_ade = b.toDouble();
    *best_step = bs.toInt();
  } catch (const c10::Error& e) {
    return absl::DataLossError(absl::StrCat(path, ": ", e.what_without_backtrace()));
  }
  return absl::OkStatus();
}

}  // namespace

PredictionErrors EvaluateGst(GstNet& net, const TrajectoryData& data, int first_episode,
                             int end_episode, int batch, int64_t max_windows) {
  torch::NoGradGuard no_grad;
  const GstDims& dims = net->dims();
  ErrorSum sum;
  ForEachBatch(Subsample(WindowFrames(data, first_episode, end_episode), max_windows), batch,
               [&](const std::vector<int64_t>& frames) {
                 const Windows w = MakeWindows(data, frames, dims.history, dims.horizon);
                 sum.Add(net->forward({w.positions, w.valid}, 1.0, /*hard=*/true).positions, w);
               });
  return sum.Result("gst");
}

std::vector<PredictionErrors> EvaluateRecorded(const TrajectoryData& data, int horizon,
                                               int first_episode, int end_episode,
                                               int64_t max_windows) {
  if (data.horizon != horizon) return {};
  const int64_t h = data.humans, k = horizon;
  ErrorSum const_vel, truth;
  ForEachBatch(
      Subsample(WindowFrames(data, first_episode, end_episode), max_windows), 256,
      [&](const std::vector<int64_t>& frames) {
        const Windows w = MakeWindows(data, frames, /*history=*/1, horizon);
        const int64_t b = static_cast<int64_t>(frames.size());
        for (auto [source, sum] : {std::pair{&data.const_vel, &const_vel},
                                   std::pair{&data.truth, &truth}}) {
          torch::Tensor predicted = torch::empty({b, k, w.valid.size(2), 2});
          float* out = predicted.data_ptr<float>();
          const int64_t width = w.valid.size(2);
          for (int64_t s = 0; s < b; ++s) {
            for (int64_t kk = 0; kk < k; ++kk) {
              for (int64_t j = 0; j < width; ++j) {
                const int32_t i = w.human[s * width + j];
                float* o = &out[2 * ((s * k + kk) * width + j)];
                if (i < 0) {
                  o[0] = o[1] = 0.0f;
                  continue;
                }
                const float* p = &(*source)[2 * ((frames[s] * h + i) * k + kk)];
                o[0] = p[0];
                o[1] = p[1];
              }
            }
          }
          sum->Add(predicted, w);
        }
      });
  return {const_vel.Result("const_vel"), truth.Result("truth")};
}

absl::StatusOr<TrainResult> TrainGst(const TrainOptions& o) {
  if (o.steps < 1 || o.batch < 1 || o.eval_every < 1 || !(o.lr > 0) || !(o.tau_start > 0) ||
      !(o.tau_end > 0) || !(o.validation_fraction > 0 && o.validation_fraction < 1)) {
    return absl::InvalidArgumentError(
        "predictor train: steps, batch, eval_every, lr, the temperatures must be > 0 and "
        "validation_fraction in (0, 1)");
  }
  if (o.dims.history < 2 || o.dims.horizon < 1 || o.dims.embed % o.dims.node_heads != 0) {
    return absl::InvalidArgumentError(
        "predictor train: history >= 2, horizon >= 1, embed a multiple of node_heads");
  }
  absl::StatusOr<TrajectoryData> data = LoadTrajectories(o.data);
  if (!data.ok()) return data.status();
  const int episodes = data->episodes();
  const int held_out = std::max(1, static_cast<int>(std::lround(episodes * o.validation_fraction)));
  if (episodes - held_out < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        o.data, " has ", episodes, " episodes: too few to hold some out for validation"));
  }
  const int train_end = episodes - held_out;
  const std::vector<int64_t> train_frames = WindowFrames(*data, 0, train_end);
  if (train_frames.empty()) return absl::InvalidArgumentError(o.data + ": no training windows");

  std::error_code ec;
  std::filesystem::create_directories(o.out, ec);
  if (ec) return absl::UnavailableError(absl::StrCat("cannot create ", o.out, ": ", ec.message()));
  const std::string checkpoint = o.out + "/checkpoint.pt";
  const std::string model_path = o.out + "/gst.pt";
  const std::string csv_path = o.out + "/train.csv";

  torch::manual_seed(o.seed);  // initial weights
  GstNet net(o.dims);
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(o.lr));
  int64_t step = 0, best_step = 0;
  double best_ade = std::numeric_limits<double>::infinity();
  if (std::filesystem::exists(checkpoint)) {
    if (!o.resume) {
      return absl::AlreadyExistsError(absl::StrCat(
          o.out, " already holds a predictor run; --resume continues it, or choose another --out"));
    }
    if (absl::Status s = LoadCheckpoint(checkpoint, net, adam, &step, &best_ade, &best_step);
        !s.ok()) {
      return s;
    }
  } else {
    std::ofstream(csv_path) << "step,train_nll,val_ade,val_fde,tau,seconds\n";
  }
  GstModelInfo info;
  info.dims = o.dims;
  info.time_step = data->time_step;
  info.origin = absl::StrCat("crowdrl predictor train on ", o.data, " (", data->origin, ")");

  const auto started = std::chrono::steady_clock::now();
  const int64_t first_step = step;
  double nll_sum = 0.0;
  int nll_count = 0;
  while (step < o.steps) {
    // Everything random in a step comes from (seed, step): a resumed run
    // draws what the uninterrupted one would have.
    std::mt19937_64 rng(o.seed * 0x9E3779B97F4A7C15ULL + static_cast<uint64_t>(step));
    torch::manual_seed(o.seed * 1000003ULL + static_cast<uint64_t>(step));
    std::uniform_int_distribution<size_t> pick(0, train_frames.size() - 1);
    std::vector<int64_t> frames(o.batch);
    for (int64_t& f : frames) f = train_frames[pick(rng)];
    const double tau =
        o.tau_start * std::pow(o.tau_end / o.tau_start, static_cast<double>(step) / o.steps);
    const Windows w = MakeWindows(*data, frames, o.dims.history, o.dims.horizon);
    const GstOutput out = net->forward({w.positions, w.valid}, tau, /*hard=*/false);
    const torch::Tensor loss = GaussianNll(out, w.target, w.target_mask);
    adam.zero_grad();
    loss.backward();
    torch::nn::utils::clip_grad_norm_(net->parameters(), kMaxGradNorm);
    adam.step();
    nll_sum += loss.item<double>();
    ++nll_count;
    ++step;
    if (step % o.eval_every != 0 && step != o.steps) continue;

    const PredictionErrors val =
        EvaluateGst(net, *data, train_end, episodes, 256, o.max_eval_windows);
    if (val.ade < best_ade) {
      best_ade = val.ade;
      best_step = step;
      if (absl::Status s = SaveGstModel(model_path, net, info); !s.ok()) return s;
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    std::ofstream(csv_path, std::ios::app)
        << step << "," << nll_sum / nll_count << "," << val.ade << "," << val.fde << "," << tau
        << "," << seconds << "\n";
    if (absl::Status s = SaveCheckpoint(checkpoint, net, adam, step, best_ade, best_step); !s.ok()) {
      return s;
    }
    if (o.progress) {
      const double rate = (step - first_step) / std::max(seconds, 1e-9);
      o.progress(absl::StrFormat(
          "crowdrl predictor train: step %d/%d (%.0f%%) | nll %.3f | val ADE %.3f m, FDE %.3f m "
          "(best ADE %.3f at step %d) | tau %.3f | %.0f steps/s | ETA %.0f s",
          step, o.steps, 100.0 * step / o.steps, nll_sum / nll_count, val.ade, val.fde, best_ade,
          best_step, tau, rate, (o.steps - step) / std::max(rate, 1e-9)));
    }
    nll_sum = 0.0;
    nll_count = 0;
    if (o.stop_after > 0 && step >= o.stop_after) break;
  }
  TrainResult result;
  result.steps = step;
  result.best_ade = best_ade;
  result.best_step = best_step;
  result.model_path = model_path;
  return result;
}

}  // namespace crowdrl::predictor
