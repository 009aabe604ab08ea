// How the config's enum fields are written by people: the value's name in
// lower case ("const_vel" for EnvConfig::CONST_VEL), in text-format files
// quoted or not (`predictor: "const_vel"`, `predictor: const_vel`) and in
// `--set env.predictor=const_vel`. The value's own name (`CONST_VEL`) is
// accepted too. crowdrl writes the quoted spelling, so config files and run
// directories read as they did when these fields were strings.
//
// Stock text format knows only the unquoted name; RewriteEnumSpellings turns
// a file's spellings into names before protobuf parses it.
#ifndef CROWDRL_CONFIG_ENUM_SPELLING_H_
#define CROWDRL_CONFIG_ENUM_SPELLING_H_

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "google/protobuf/descriptor.h"
#include "google/protobuf/generated_enum_reflection.h"

namespace crowdrl {

// "const_vel" for CONST_VEL; "unknown(7)" for a number the enum lacks (an
// open proto3 enum can hold one).
inline std::string EnumSpelling(const google::protobuf::EnumDescriptor* type, int number) {
  const google::protobuf::EnumValueDescriptor* v = type->FindValueByNumber(number);
  return v == nullptr ? absl::StrCat("unknown(", number, ")") : absl::AsciiStrToLower(v->name());
}

template <typename E>
std::string EnumSpelling(E value) {
  return EnumSpelling(google::protobuf::GetEnumDescriptor<E>(), static_cast<int>(value));
}

// The value spelled `text` (lower-case spelling or exact name), or null.
// The unspecified 0 is found only by its exact name.
const google::protobuf::EnumValueDescriptor* FindEnumSpelling(
    const google::protobuf::EnumDescriptor* type, absl::string_view text);

// The spellings of every value but 0, comma-separated: "lite, crowdnav, dsrnn".
std::string EnumSpellings(const google::protobuf::EnumDescriptor* type);

// True for a value the enum defines, other than the unspecified 0.
bool IsSpecifiedEnum(const google::protobuf::EnumDescriptor* type, int number);

// Text format of `root` with every enum field's value written as a spelling
// (`kind: "lite"`, `kind: lite`) replaced by the value's name, padded with
// spaces so that every later column stays where it was (protobuf's errors
// keep pointing at the right place). A spelling the enum does not have is an
// error naming source:line:column, the field's path and the valid
// spellings. Text it cannot follow (a syntax error, an extension, a list of
// messages) is returned unchanged from that point on, for protobuf's parser
// to report.
absl::StatusOr<std::string> RewriteEnumSpellings(absl::string_view text,
                                                 const google::protobuf::Descriptor* root,
                                                 absl::string_view source);

}  // namespace crowdrl

#endif  // CROWDRL_CONFIG_ENUM_SPELLING_H_
