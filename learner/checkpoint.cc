#include "learner/checkpoint.h"

#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/string_view.h"
#include "common/files.h"
#include "config/config.h"
#include "config/enum_spelling.h"
#include "policy/policy.h"
#include "policy/weights.h"

namespace crowdrl::learner {
namespace {

constexpr char kFormat[] = "crowdrl-checkpoint-v1";

}  // namespace

std::string CheckpointPath(const std::string& dir, int64_t updates) {
  return absl::StrFormat("%s/ckpt-%09d.pt", dir, updates);
}

absl::Status SaveCheckpoint(const std::string& path, const v1::RunConfig& config,
                            const TrainingCounters& counters, policy::ActorCritic& net,
                            torch::optim::Optimizer* optimizer, at::Generator* generator,
                            const RunningMeanStd* return_stats) {
  // Serialized in memory, then written by us: LibTorch's file writer throws
  // from its destructor when the disk is full (std::terminate), and cannot
  // say which file failed.
  std::ostringstream bytes;
  try {
    torch::serialize::OutputArchive archive;
    archive.write("format", c10::IValue(std::string(kFormat)));
    archive.write("config", c10::IValue(ConfigToText(config)));
    archive.write("counters", torch::tensor({counters.updates, counters.env_steps,
                                             counters.policy_version},
                                            torch::kInt64));
    if (generator != nullptr) archive.write("generator", generator->get_state());
    if (return_stats != nullptr) {
      archive.write("return_stats",
                    torch::tensor({return_stats->count, return_stats->mean, return_stats->var},
                                  torch::kFloat64));
    }
    policy::WriteWeights(archive, net);
    if (optimizer != nullptr) {
      torch::serialize::OutputArchive opt;
      optimizer->save(opt);
      archive.write("optimizer", opt);
    }
    archive.save_to(bytes);
  } catch (const c10::Error& e) {
    return absl::InternalError(absl::StrCat("serializing checkpoint ", path,
                                            " failed: ", e.what_without_backtrace()));
  }
  const absl::Status written = WriteFileAtomically(path, bytes.str());
  if (!written.ok()) {
    return absl::InternalError(
        absl::StrCat("writing checkpoint ", path, " failed: ", written.message()));
  }
  return absl::OkStatus();
}

absl::StatusOr<CheckpointContents> LoadCheckpoint(const std::string& path,
                                                  policy::ActorCritic* expected,
                                                  torch::optim::Optimizer* optimizer,
                                                  at::Generator* generator) {
  if (!std::filesystem::exists(path)) {
    return absl::NotFoundError(absl::StrCat("checkpoint ", path, " does not exist"));
  }
  CheckpointContents out;
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(path);
    c10::IValue format;
    if (!archive.try_read("format", format) || !format.isString() ||
        format.toStringRef() != kFormat) {
      return absl::InvalidArgumentError(
          absl::StrCat("checkpoint ", path, " is not a ", kFormat, " file"));
    }
    c10::IValue config_text;
    archive.read("config", config_text);
    const absl::Status parsed = MergeConfigText(config_text.toStringRef(),
                                                absl::StrCat(path, " (config)"), &out.config);
    if (!parsed.ok()) return parsed;
    FillFieldsAddedLater(&out.config);
    torch::Tensor counters;
    archive.read("counters", counters);
    if (counters.numel() != 3) {
      return absl::InvalidArgumentError(absl::StrCat("checkpoint ", path, ": bad counters"));
    }
    out.counters = {counters[0].item<int64_t>(), counters[1].item<int64_t>(),
                    counters[2].item<int64_t>()};
    if (expected != nullptr) {
      out.net = *expected;
    } else {
      absl::StatusOr<policy::ActorCritic> net = policy::MakeNetwork(out.config);
      if (!net.ok()) {
        return absl::InvalidArgumentError(
            absl::StrCat("checkpoint ", path, ": ", net.status().message()));
      }
      out.net = *net;
    }
    const absl::Status weights =
        policy::ReadWeights(absl::StrCat("checkpoint ", path), archive, out.net);
    if (!weights.ok()) return weights;
    if (optimizer != nullptr) {
      torch::serialize::InputArchive opt;
      if (!archive.try_read("optimizer", opt)) {
        return absl::InvalidArgumentError(
            absl::StrCat("checkpoint ", path, " has no optimizer state to resume from"));
      }
      optimizer->load(opt);
    }
    if (generator != nullptr) {
      torch::Tensor state;
      if (archive.try_read("generator", state)) generator->set_state(state);
    }
    torch::Tensor stats;
    if (archive.try_read("return_stats", stats)) {
      if (stats.numel() != 3 || stats.scalar_type() != torch::kFloat64) {
        return absl::InvalidArgumentError(
            absl::StrCat("checkpoint ", path, ": bad return_stats"));
      }
      const RunningMeanStd restored{stats[1].item<double>(), stats[2].item<double>(),
                                    stats[0].item<double>()};
      if (!std::isfinite(restored.mean) || !(restored.var >= 0) ||
          !std::isfinite(restored.var) || !(restored.count > 0)) {
        return absl::InvalidArgumentError(
            absl::StrCat("checkpoint ", path, ": return_stats out of range"));
      }
      out.return_stats = restored;
    }
  } catch (const c10::Error& e) {
    return absl::DataLossError(absl::StrCat("checkpoint ", path,
                                            " is corrupt or truncated: ",
                                            e.what_without_backtrace()));
  } catch (const std::exception& e) {
    return absl::DataLossError(
        absl::StrCat("checkpoint ", path, " is corrupt or truncated: ", e.what()));
  }
  return out;
}

absl::StatusOr<TrainingCounters> LoadInitialWeights(const v1::RunConfig& config,
                                                    policy::ActorCritic* net) {
  const std::string& path = config.policy().init_checkpoint();
  if (path.empty()) return TrainingCounters{};
  const auto fail = [&path](absl::StatusCode code, absl::string_view why) {
    return absl::Status(code, absl::StrCat("policy.init_checkpoint ", path, ": ", why));
  };
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    return fail(absl::StatusCode::kInvalidArgument,
                "is a directory; `crowdrl train` and `crowdrl learner` resolve a run directory "
                "to its checkpoints/best.pt, elsewhere name the checkpoint file");
  }
  // Read the stored config first, so that another kind of network is named
  // as such rather than as a list of mismatched tensor shapes.
  absl::StatusOr<CheckpointContents> stored = LoadCheckpoint(path);
  if (!stored.ok()) return fail(stored.status().code(), stored.status().message());
  const v1::PolicyConfig::Kind kind = stored->config.policy().kind();
  if (kind != config.policy().kind()) {
    return fail(absl::StatusCode::kInvalidArgument,
                absl::StrCat("holds a `", EnumSpelling(kind), "` network and this run trains `",
                             EnumSpelling(config.policy().kind()), "` (policy.kind)"));
  }
  absl::StatusOr<CheckpointContents> loaded = LoadCheckpoint(path, net);
  if (!loaded.ok()) return fail(loaded.status().code(), loaded.status().message());
  return loaded->counters;
}

absl::StatusOr<std::string> LoadNewestUsable(
    const std::string& dir, const std::function<absl::Status(const std::string&)>& load,
    std::vector<FailedCheckpoint>* failed) {
  const std::vector<std::string> all = ListCheckpoints(dir);
  if (all.empty()) return absl::NotFoundError(absl::StrCat("no checkpoint in ", dir));
  std::string errors;
  for (auto it = all.rbegin(); it != all.rend(); ++it) {
    const absl::Status status = load(*it);
    if (status.ok()) return *it;
    failed->push_back({*it, status});
    absl::StrAppend(&errors, errors.empty() ? "" : "; ", status.message());
  }
  return absl::DataLossError(absl::StrCat("no usable checkpoint in ", dir, ": ", errors));
}

std::vector<std::string> ListCheckpoints(const std::string& dir) {
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (absl::StartsWith(name, "ckpt-") && absl::EndsWith(name, ".pt")) {
      files.push_back(entry.path().string());
    }
  }
  std::sort(files.begin(), files.end());  // zero-padded update counts
  return files;
}

absl::Status PruneCheckpoints(const std::string& dir, int keep_last) {
  std::vector<std::string> files = ListCheckpoints(dir);
  for (size_t i = 0; i + keep_last < files.size(); ++i) {
    std::error_code ec;
    std::filesystem::remove(files[i], ec);
    if (ec) {
      return absl::InternalError(
          absl::StrCat("removing old checkpoint ", files[i], " failed: ", ec.message()));
    }
  }
  return absl::OkStatus();
}

}  // namespace crowdrl::learner
