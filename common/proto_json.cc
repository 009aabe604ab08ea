#include "common/proto_json.h"

#include <algorithm>
#include <limits>

#include "absl/strings/str_cat.h"
#include "common/files.h"
#include "common/status_macros.h"
#include "google/protobuf/util/json_util.h"

namespace crowdrl {

int32_t SaturatingInt32(int64_t value) {
  return static_cast<int32_t>(std::clamp<int64_t>(value, std::numeric_limits<int32_t>::min(),
                                                  std::numeric_limits<int32_t>::max()));
}

std::string ProtoToJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  std::string out;
  // Printing a message that exists cannot fail (no Any, no custom types).
  (void)google::protobuf::util::MessageToJsonString(message, &out, options);
  out += "\n";
  return out;
}

absl::Status ProtoFromJson(const std::string& text, const std::string& source,
                           google::protobuf::Message* message) {
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = true;
  const auto status = google::protobuf::util::JsonStringToMessage(text, message, options);
  if (!status.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(source, ": not a valid ",
                                                   message->GetDescriptor()->full_name(),
                                                   " in JSON (", std::string(status.message()),
                                                   ")"));
  }
  return absl::OkStatus();
}

absl::Status WriteProtoJson(const std::string& path, const google::protobuf::Message& message) {
  return WriteFileAtomically(path, ProtoToJson(message));
}

absl::Status ReadProtoJson(const std::string& path, google::protobuf::Message* message) {
  CROWDRL_ASSIGN_OR_RETURN(const std::string text, ReadFileToString(path));
  return ProtoFromJson(text, path, message);
}

}  // namespace crowdrl
