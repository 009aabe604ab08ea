#include "learner/run_directory.h"

#include <cmath>
#include <filesystem>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "common/files.h"
#include "common/proto_json.h"
#include "common/status_macros.h"

namespace crowdrl::learner {
namespace {

std::string Num(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return absl::StrFormat("%.9g", v);
}
std::string Opt(bool defined, double v) { return defined ? Num(v) : std::string(); }

// Keeps `header` and the rows of updates <= `updates`; the first column is
// the update. No file: just the header.
absl::Status TruncateCsv(const std::string& path, absl::string_view header, int64_t updates) {
  absl::StatusOr<std::string> text = ReadFileToString(path);
  std::string kept = absl::StrCat(header, "\n");
  if (text.ok()) {
    bool first = true;
    for (absl::string_view line : absl::StrSplit(*text, '\n', absl::SkipEmpty())) {
      if (first) {
        first = false;
        continue;
      }
      int64_t update = 0;
      if (absl::SimpleAtoi(line.substr(0, line.find(',')), &update) && update <= updates) {
        absl::StrAppend(&kept, line, "\n");
      }
    }
  } else if (!absl::IsNotFound(text.status())) {
    return text.status();
  }
  return WriteFileAtomically(path, kept);
}

}  // namespace

const char* RunDirectory::CurvesHeader() {
  return "update,policy_version,env_steps,wall_time_s,env_steps_per_s,policy_loss,value_loss,"
         "entropy,approx_kl,clip_fraction,grad_norm,explained_variance,lr,update_seconds,chunks,"
         "mean_policy_lag,episodes,mean_return,success_rate,collision_rate,timeout_rate,"
         "dropped_chunks";
}

std::string RunDirectory::CurveLine(const CurveRow& r) {
  const bool any = r.episodes > 0;
  const UpdateStats& s = r.stats;
  return absl::StrCat(
      r.update, ",", r.policy_version, ",", r.env_steps, ",", Num(r.wall_time_s), ",",
      Num(r.env_steps_per_s), ",", Num(s.policy_loss), ",", Num(s.value_loss), ",",
      Num(s.entropy), ",", Num(s.approx_kl), ",", Num(s.clip_fraction), ",", Num(s.grad_norm),
      ",", Num(s.explained_variance), ",", Num(s.lr), ",", Num(s.update_seconds), ",", r.chunks,
      ",", Num(r.mean_policy_lag), ",", r.episodes, ",", Opt(any, r.mean_return), ",",
      Opt(any, r.success_rate), ",", Opt(any, r.collision_rate), ",", Opt(any, r.timeout_rate),
      ",", r.dropped_chunks, "\n");
}

absl::Status RunDirectory::Acquire() {
  CROWDRL_RETURN_IF_ERROR(MakeDirectories(checkpoints()));
  absl::StatusOr<std::unique_ptr<FileLock>> lock = FileLock::TryAcquire(root_ + "/learner.lock");
  if (!lock.ok()) {
    return absl::FailedPreconditionError(absl::StrCat("run directory ", root_,
                                                      " is in use by another learner (",
                                                      lock.status().message(), ")"));
  }
  lock_ = std::move(*lock);
  return absl::OkStatus();
}

absl::Status RunDirectory::StartFresh(const char* validation_header) {
  std::error_code ec;
  std::filesystem::remove(best_weights(), ec);
  std::filesystem::remove(best_info(), ec);
  std::filesystem::remove(validation(), ec);
  CROWDRL_RETURN_IF_ERROR(WriteFileAtomically(curves(), absl::StrCat(CurvesHeader(), "\n")));
  if (validation_header == nullptr) return absl::OkStatus();
  return WriteFileAtomically(validation(), absl::StrCat(validation_header, "\n"));
}

absl::Status RunDirectory::TruncateTo(int64_t updates, const char* validation_header) {
  CROWDRL_RETURN_IF_ERROR(TruncateCsv(curves(), CurvesHeader(), updates));
  if (validation_header == nullptr) return absl::OkStatus();
  return TruncateCsv(validation(), validation_header, updates);
}

absl::Status RunDirectory::RemoveSummary() {
  std::error_code ec;
  std::filesystem::remove(summary(), ec);
  if (ec) {
    return absl::InternalError(
        absl::StrCat("cannot remove the previous ", summary(), ": ", ec.message()));
  }
  return absl::OkStatus();
}

absl::StatusOr<PersistedState> RunDirectory::ReadState() const {
  absl::StatusOr<std::string> text = ReadFileToString(state());
  if (absl::IsNotFound(text.status())) return PersistedState{};
  CROWDRL_RETURN_IF_ERROR(text.status());
  PersistedState s;
  for (absl::string_view line : absl::StrSplit(*text, '\n', absl::SkipEmpty())) {
    const std::vector<absl::string_view> kv = absl::StrSplit(line, ' ');
    bool ok = kv.size() == 2;
    if (ok && kv[0] == "policy_version_high") {
      ok = absl::SimpleAtoi(kv[1], &s.version_high);
    } else if (ok && kv[0] == "leases_issued") {
      ok = absl::SimpleAtoi(kv[1], &s.leases_issued);
    }
    if (!ok) {
      return absl::DataLossError(absl::StrCat(state(), ": cannot parse line \"", line, "\""));
    }
  }
  return s;
}

absl::Status RunDirectory::WriteState(const PersistedState& s) const {
  return WriteFileAtomically(state(), absl::StrCat("policy_version_high ", s.version_high,
                                                   "\nleases_issued ", s.leases_issued, "\n"));
}

absl::Status RunDirectory::AppendCurve(const CurveRow& row) const {
  return AppendToFile(curves(), CurveLine(row));
}

absl::Status RunDirectory::AppendValidation(const std::string& line) const {
  return AppendToFile(validation(), line);
}

absl::StatusOr<BestInfo> RunDirectory::ReadBestInfo() const {
  if (!std::filesystem::exists(best_weights())) {
    return absl::NotFoundError(absl::StrCat(best_weights(), " does not exist"));
  }
  v1::BestCheckpointInfo info;
  if (absl::Status read = ReadProtoJson(best_info(), &info); !read.ok()) {
    if (absl::IsNotFound(read)) return read;
    return absl::DataLossError(read.message());
  }
  if (!info.has_update()) return absl::DataLossError(absl::StrCat(best_info(), ": no update"));
  auto finite = [](bool has, double v) { return has && std::isfinite(v); };
  BestInfo best;
  best.update = info.update();
  const bool by_validation = info.selected_by() == "validation";
  if (by_validation &&
      finite(info.has_validation_success_rate(), info.validation_success_rate()) &&
      finite(info.has_validation_mean_return(), info.validation_mean_return())) {
    best.validation =
        ValidationScore{info.validation_success_rate(), info.validation_mean_return()};
  } else if (!by_validation && finite(info.has_mean_return(), info.mean_return())) {
    best.mean_return = info.mean_return();
  } else {
    return absl::DataLossError(absl::StrCat(best_info(), ": no finite score of its selected_by"));
  }
  return best;
}

absl::Status RunDirectory::WriteBestInfo(const v1::BestCheckpointInfo& info) const {
  return WriteProtoJson(best_info(), info);
}

}  // namespace crowdrl::learner
