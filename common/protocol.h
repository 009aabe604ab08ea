// Constants of the actor-learner protocol that both sides need
// (proto/crowdrl/v1/learner.proto).
#ifndef CROWDRL_COMMON_PROTOCOL_H_
#define CROWDRL_COMMON_PROTOCOL_H_

#include <cstddef>
#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace crowdrl {

// Metadata key naming the lease a StreamTrajectories call belongs to.
inline constexpr char kLeaseMetadataKey[] = "crowdrl-lease-id";
// Weights are streamed in parts of at most this many bytes.
inline constexpr size_t kWeightsPartBytes = 256 << 10;
// The largest serialized policy an actor assembles (the crowdnav network is
// ~10 MB): a learner announcing more parts, or sending bigger ones, is broken
// or hostile, and the actor drops the stream instead of growing without bound.
inline constexpr size_t kMaxWeightsBytes = size_t{256} << 20;
// Client keepalive: a ping after this much idle time, and the connection is
// dropped when no answer comes within the timeout (a stopped learner is
// noticed). The server accepts pings this often.
inline constexpr int kKeepaliveTimeMs = 10000;
inline constexpr int kKeepaliveTimeoutMs = 5000;

// Every reason a learner refuses or drops a chunk (the table is in
// docs/distributed.md), and its one spelling in ChunkAck.reason and metrics
// labels (kChunkRefusalReasons, in enum order). Metrics export each one from
// the start.
enum class ChunkRefusal : uint8_t {
  kInvalidTensor, kUnknownLease, kSlotMismatch, kFutureVersion, kDuplicateSequence,
  kQueueFull, kStaleVersion, kSurplus, kTrainingDone, kTooLarge, kWrongStream,
  kSequenceJump, kNonFiniteUpdate, kUndecodable,
};
inline constexpr const char* kChunkRefusalReasons[] = {
    "invalid_tensor", "unknown_lease",     "slot_mismatch", "future_version",
    "duplicate_sequence", "queue_full",    "stale_version", "surplus",
    "training_done",  "too_large",         "wrong_stream",  "sequence_jump",
    "non_finite_update", "undecodable"};
inline const char* ReasonName(ChunkRefusal reason) {
  return kChunkRefusalReasons[static_cast<int>(reason)];
}

// Every reason the learner refuses a call for its credentials (UNAUTHENTICATED;
// common/security.h CheckCall), spelled as kAuthFailureReasons. Metrics export
// each one from the start.
enum class AuthFailure : uint8_t { kMissingToken, kBadToken, kNoClientCertificate };
inline constexpr const char* kAuthFailureReasons[] = {"missing_token", "bad_token",
                                                      "no_client_certificate"};
inline const char* ReasonName(AuthFailure reason) {
  return kAuthFailureReasons[static_cast<int>(reason)];
}

// A refusal: a status whose message is "<reason>: <detail>" for people and
// which carries the reason as a payload for code, so nothing parses messages.
absl::Status Refusal(absl::StatusCode code, ChunkRefusal reason, absl::string_view detail);
absl::Status Refusal(absl::StatusCode code, AuthFailure reason, absl::string_view detail);
// The reason a status made by Refusal() carries; empty for any other status.
std::string ReasonOf(const absl::Status& status);

}  // namespace crowdrl

#endif  // CROWDRL_COMMON_PROTOCOL_H_
