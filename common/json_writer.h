// A small streaming JSON writer for CLI output (scenario, rollout, eval).
// Numbers are written with 17 significant digits so that doubles round-trip;
// non-finite numbers become null (JSON has no NaN).
#ifndef CROWDRL_COMMON_JSON_WRITER_H_
#define CROWDRL_COMMON_JSON_WRITER_H_

#include <string>
#include <vector>

#include "absl/strings/string_view.h"

namespace crowdrl {

class JsonWriter {
 public:
  JsonWriter& BeginObject();
  JsonWriter& EndObject();
  JsonWriter& BeginArray();
  JsonWriter& EndArray();
  JsonWriter& Key(absl::string_view key);
  JsonWriter& Value(double v);
  JsonWriter& Value(int v) { return Int(v); }
  JsonWriter& Value(long long v) { return Int(v); }
  JsonWriter& Int(long long v);
  JsonWriter& Bool(bool v);
  JsonWriter& String(absl::string_view v);
  // Shorthand for Key(k).Value(v).
  template <typename T>
  JsonWriter& Field(absl::string_view key, const T& v) {
    Key(key);
    return Value(v);
  }
  JsonWriter& Field(absl::string_view key, absl::string_view v) {
    Key(key);
    return String(v);
  }
  JsonWriter& Field(absl::string_view key, const std::string& v) {
    return Field(key, absl::string_view(v));
  }
  JsonWriter& Field(absl::string_view key, const char* v) {
    return Field(key, absl::string_view(v));
  }
  JsonWriter& Field(absl::string_view key, bool v) {
    Key(key);
    return Bool(v);
  }
  const std::string& str() const { return out_; }
  void Clear();

 private:
  void Separate();
  void WriteQuoted(absl::string_view v);
  std::string out_;
  std::vector<bool> first_;  // per open container: no element yet
  bool after_key_ = false;
};

}  // namespace crowdrl

#endif  // CROWDRL_COMMON_JSON_WRITER_H_
