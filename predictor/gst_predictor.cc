#include "predictor/gst_predictor.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "common/files.h"
#include "policy/weights.h"

namespace crowdrl::predictor {
namespace {

constexpr char kFormat[] = "crowdrl-gst-predictor";
constexpr int64_t kVersion = 1;

struct DimField {
  const char* name;
  int GstDims::*field;
};
constexpr DimField kDimFields[] = {
    {"history", &GstDims::history},         {"horizon", &GstDims::horizon},
    {"embed", &GstDims::embed},             {"node_heads", &GstDims::node_heads},
    {"edge_heads", &GstDims::edge_heads},   {"edge_hidden", &GstDims::edge_hidden},
    {"feedforward", &GstDims::feedforward}, {"lstm_hidden", &GstDims::lstm_hidden},
};
constexpr int kMaxDim = 4096;

}  // namespace

absl::Status SaveArchive(torch::serialize::OutputArchive& archive, const std::string& path) {
  std::ostringstream bytes;
  try {
    archive.save_to(bytes);
  } catch (const c10::Error& e) {
    return absl::InternalError(
        absl::StrCat("cannot serialize ", path, ": ", e.what_without_backtrace()));
  }
  return WriteFileAtomically(path, bytes.str());
}

absl::Status LoadArchive(const std::string& path, const std::string& what,
                         const std::string& written_by,
                         torch::serialize::InputArchive* archive) {
  if (!std::filesystem::is_regular_file(path)) {
    return absl::NotFoundError(absl::StrCat("no ", what, " file ", path));
  }
  try {
    archive->load_from(path);
  } catch (const c10::Error& e) {
    return absl::DataLossError(absl::StrCat(path, " is not a LibTorch archive (a crowdrl ", what,
                                            " file is written by ", written_by, "): ",
                                            e.what_without_backtrace()));
  }
  return absl::OkStatus();
}

absl::Status SaveGstModel(const std::string& path, GstNet& net, const GstModelInfo& info) {
  torch::serialize::OutputArchive archive;
  archive.write("format", c10::IValue(std::string(kFormat)));
  archive.write("version", c10::IValue(kVersion));
  for (const DimField& f : kDimFields) {
    archive.write(absl::StrCat("dims.", f.name), c10::IValue(int64_t{info.dims.*f.field}));
  }
  archive.write("time_step", c10::IValue(info.time_step));
  archive.write("origin", c10::IValue(info.origin));
  policy::WriteModuleWeights(archive, *net);
  return SaveArchive(archive, path);
}

absl::StatusOr<std::pair<GstNet, GstModelInfo>> LoadGstModel(const std::string& path) {
  torch::serialize::InputArchive archive;
  if (absl::Status s = LoadArchive(path, "predictor model", "`crowdrl predictor train`", &archive);
      !s.ok()) {
    return s;
  }
  c10::IValue format, version;
  if (!archive.try_read("format", format) || !format.isString() ||
      format.toStringRef() != kFormat) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, " is not a crowdrl trajectory-predictor model (a policy checkpoint? those go to "
              "--checkpoint, predictor models to env.predictor_model)"));
  }
  if (!archive.try_read("version", version) || !version.isInt() ||
      version.toInt() != kVersion) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": predictor model version ",
                     version.isInt() ? std::to_string(version.toInt()) : "?",
                     ", this crowdrl reads version ", kVersion));
  }
  GstModelInfo info;
  for (const DimField& f : kDimFields) {
    c10::IValue value;
    if (!archive.try_read(absl::StrCat("dims.", f.name), value) || !value.isInt() ||
        value.toInt() < 1 || value.toInt() > kMaxDim) {
      return absl::InvalidArgumentError(
          absl::StrCat(path, ": missing or out-of-range dims.", f.name));
    }
    info.dims.*f.field = static_cast<int>(value.toInt());
  }
  if (info.dims.embed % info.dims.node_heads != 0 || info.dims.history < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": inconsistent dims (embed ", info.dims.embed, ", node_heads ",
                     info.dims.node_heads, ", history ", info.dims.history, ")"));
  }
  c10::IValue time_step, origin;
  if (!archive.try_read("time_step", time_step) || !time_step.isDouble() ||
      !(time_step.toDouble() > 0.0)) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": missing time_step"));
  }
  info.time_step = time_step.toDouble();
  if (archive.try_read("origin", origin) && origin.isString()) info.origin = origin.toStringRef();
  GstNet net(info.dims);
  if (absl::Status s = policy::ReadModuleWeights(path, archive, *net); !s.ok()) return s;
  net->eval();
  return std::make_pair(std::move(net), std::move(info));
}

GstPredictor::GstPredictor(GstNet net, GstModelInfo info)
    : info_(std::move(info)), inference_(*net) {}

void GstPredictor::Predict(int batch, int humans, const float* positions,
                           const uint8_t* valid, float* out) const {
  const int64_t t = info_.dims.history, k = info_.dims.horizon;
  const int64_t n = humans;
  std::fill(out, out + batch * n * k * 2, 0.0f);
  // Only the humans seen at the newest frame are predicted, and only their
  // histories are read (the model's input contract, predictor/
  // trajectories.h): pack them into the columns of a narrower batch.
  std::vector<int32_t> column_human;
  int64_t width = 0;
  for (int64_t b = 0; b < batch; ++b) {
    int64_t seen = 0;
    for (int64_t i = 0; i < n; ++i) seen += valid[(b * t + t - 1) * n + i] != 0;
    width = std::max(width, seen);
  }
  if (width == 0) return;
  column_human.assign(batch * width, -1);
  std::vector<float> pos(batch * t * width * 2, 0.0f);
  std::vector<uint8_t> val(batch * t * width, 0);
  for (int64_t b = 0; b < batch; ++b) {
    int64_t j = 0;
    for (int64_t i = 0; i < n; ++i) {
      if (!valid[(b * t + t - 1) * n + i]) continue;
      column_human[b * width + j] = static_cast<int32_t>(i);
      for (int64_t f = 0; f < t; ++f) {
        const int64_t from = (b * t + f) * n + i, to = (b * t + f) * width + j;
        if (!valid[from]) continue;
        val[to] = 1;
        pos[2 * to] = positions[2 * from];
        pos[2 * to + 1] = positions[2 * from + 1];
      }
      ++j;
    }
  }
  std::vector<float> result(batch * k * width * 2);  // [B, K, W, 2]
  inference_.Predict(batch, static_cast<int>(width), pos.data(), val.data(), result.data());
  const float* r = result.data();
  for (int64_t b = 0; b < batch; ++b) {
    for (int64_t j = 0; j < width; ++j) {
      const int32_t i = column_human[b * width + j];
      if (i < 0) continue;
      for (int64_t kk = 0; kk < k; ++kk) {
        const float* from = r + 2 * ((b * k + kk) * width + j);
        float* to = out + 2 * ((b * n + i) * k + kk);
        to[0] = from[0];
        to[1] = from[1];
      }
    }
  }
}

void RegisterGstPredictorLoader() {
  env::RegisterPredictorLoader(
      [](const std::string& path) -> absl::StatusOr<env::TrajectoryPredictorPtr> {
        auto loaded = LoadGstModel(path);
        if (!loaded.ok()) return loaded.status();
        return std::make_shared<const GstPredictor>(std::move(loaded->first),
                                                    std::move(loaded->second));
      });
}

}  // namespace crowdrl::predictor
