// Writing command output to a file or standard output, with errors that name
// the path.
#ifndef CROWDRL_CLI_OUTPUT_H_
#define CROWDRL_CLI_OUTPUT_H_

#include <cstdio>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace crowdrl::cli {

class OutputFile {
 public:
  // Empty path: standard output.
  static absl::StatusOr<std::unique_ptr<OutputFile>> Open(const std::string& path);
  ~OutputFile();
  absl::Status Write(absl::string_view text);
  absl::Status Close();

 private:
  OutputFile(std::FILE* file, std::string path) : file_(file), path_(std::move(path)) {}
  std::FILE* file_;
  std::string path_;
};

// Open + Write + Close.
absl::Status WriteText(const std::string& path, absl::string_view text);

}  // namespace crowdrl::cli

#endif  // CROWDRL_CLI_OUTPUT_H_
