// Refusal reasons (common/protocol.h): one spelling per reason, carried by the
// status itself rather than parsed out of its message.
#include "common/protocol.h"

#include <set>
#include <string>

#include "gtest/gtest.h"

namespace crowdrl {
namespace {

TEST(ProtocolTest, ARefusalCarriesItsReasonAndSaysItInItsMessage) {
  const absl::Status s = Refusal(absl::StatusCode::kInvalidArgument, ChunkRefusal::kSlotMismatch,
                                 "chunk says slot 3, the lease has 1");
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ReasonOf(s), "slot_mismatch");
  EXPECT_EQ(s.message(), "slot_mismatch: chunk says slot 3, the lease has 1");
  const absl::Status auth =
      Refusal(absl::StatusCode::kUnauthenticated, AuthFailure::kBadToken, "no match");
  EXPECT_EQ(ReasonOf(auth), "bad_token");
}

TEST(ProtocolTest, AStatusThatOnlyLooksLikeARefusalHasNoReason) {
  EXPECT_EQ(ReasonOf(absl::InvalidArgumentError("stale_version: spelled in the message")), "");
  EXPECT_EQ(ReasonOf(absl::OkStatus()), "");
}

TEST(ProtocolTest, EveryReasonHasItsOwnSpellingInEnumOrder) {
  EXPECT_STREQ(ReasonName(ChunkRefusal::kInvalidTensor), "invalid_tensor");
  EXPECT_STREQ(ReasonName(ChunkRefusal::kUndecodable), "undecodable");
  EXPECT_STREQ(ReasonName(AuthFailure::kNoClientCertificate), "no_client_certificate");
  const std::set<std::string> chunk(std::begin(kChunkRefusalReasons),
                                    std::end(kChunkRefusalReasons));
  EXPECT_EQ(chunk.size(), std::size(kChunkRefusalReasons));
  EXPECT_EQ(std::size(kChunkRefusalReasons),
            static_cast<size_t>(ChunkRefusal::kUndecodable) + 1);
  EXPECT_EQ(std::size(kAuthFailureReasons),
            static_cast<size_t>(AuthFailure::kNoClientCertificate) + 1);
}

}  // namespace
}  // namespace crowdrl
