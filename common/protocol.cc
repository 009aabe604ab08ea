#include "common/protocol.h"

#include "absl/strings/cord.h"
#include "absl/strings/str_cat.h"

namespace crowdrl {
namespace {

constexpr char kReasonPayload[] = "type.crowdrl.dev/refusal_reason";

absl::Status WithReason(absl::StatusCode code, const char* reason, absl::string_view detail) {
  absl::Status status(code, absl::StrCat(reason, ": ", detail));
  status.SetPayload(kReasonPayload, absl::Cord(reason));
  return status;
}

}  // namespace

absl::Status Refusal(absl::StatusCode code, ChunkRefusal reason, absl::string_view detail) {
  return WithReason(code, ReasonName(reason), detail);
}

absl::Status Refusal(absl::StatusCode code, AuthFailure reason, absl::string_view detail) {
  return WithReason(code, ReasonName(reason), detail);
}

std::string ReasonOf(const absl::Status& status) {
  const auto reason = status.GetPayload(kReasonPayload);  // absl::optional<absl::Cord>
  return reason.has_value() ? std::string(*reason) : std::string();
}

}  // namespace crowdrl
