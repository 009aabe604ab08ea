#include "cli/output.h"

#include <cerrno>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "common/status_macros.h"

namespace crowdrl::cli {

absl::StatusOr<std::unique_ptr<OutputFile>> OutputFile::Open(
    const std::string& path) {
  if (path.empty()) {
    return std::unique_ptr<OutputFile>(new OutputFile(stdout, "<stdout>"));
  }
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat("cannot write ", path, ": ", std::strerror(errno)));
  }
  return std::unique_ptr<OutputFile>(new OutputFile(f, path));
}

OutputFile::~OutputFile() { (void)Close(); }

absl::Status OutputFile::Write(absl::string_view text) {
  if (file_ == nullptr) return absl::FailedPreconditionError("file closed");
  if (std::fwrite(text.data(), 1, text.size(), file_) != text.size()) {
    return absl::InternalError(
        absl::StrCat("write to ", path_, " failed: ", std::strerror(errno)));
  }
  return absl::OkStatus();
}

absl::Status OutputFile::Close() {
  if (file_ == nullptr) return absl::OkStatus();
  std::FILE* f = file_;
  file_ = nullptr;
  const bool ok = f == stdout ? std::fflush(f) == 0 : std::fclose(f) == 0;
  if (!ok) {
    return absl::InternalError(
        absl::StrCat("closing ", path_, " failed: ", std::strerror(errno)));
  }
  return absl::OkStatus();
}

absl::Status WriteText(const std::string& path, absl::string_view text) {
  CROWDRL_ASSIGN_OR_RETURN(std::unique_ptr<OutputFile> out, OutputFile::Open(path));
  CROWDRL_RETURN_IF_ERROR(out->Write(text));
  return out->Close();
}

}  // namespace crowdrl::cli
