// The result files as protobuf messages in JSON (proto/crowdrl/v1/
// results.proto): one schema for the writer and the reader, through
// protobuf's json_util. Field names as in the .proto, every field printed
// (zeros too), unknown fields ignored on reading.
#ifndef CROWDRL_COMMON_PROTO_JSON_H_
#define CROWDRL_COMMON_PROTO_JSON_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "google/protobuf/message.h"

namespace crowdrl {

// A count for a result file's int32 field: saturates instead of wrapping.
int32_t SaturatingInt32(int64_t value);

// One line of JSON, newline-terminated.
std::string ProtoToJson(const google::protobuf::Message& message);
// INVALID_ARGUMENT naming `source` when `text` is not such a message.
absl::Status ProtoFromJson(const std::string& text, const std::string& source,
                           google::protobuf::Message* message);

// The file at `path`, written atomically (a reader never sees half of it).
absl::Status WriteProtoJson(const std::string& path, const google::protobuf::Message& message);
// NOT_FOUND or INVALID_ARGUMENT naming `path`.
absl::Status ReadProtoJson(const std::string& path, google::protobuf::Message* message);

}  // namespace crowdrl

#endif  // CROWDRL_COMMON_PROTO_JSON_H_
