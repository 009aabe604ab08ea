// Small file helpers for the run directory; every error names the path.
#ifndef CROWDRL_COMMON_FILES_H_
#define CROWDRL_COMMON_FILES_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace crowdrl {

// Writes `<path>.tmp`, flushes it to disk and renames it over `path`: a
// reader sees the old or the new contents, never a mix.
absl::Status WriteFileAtomically(const std::string& path, absl::string_view contents);
// NOT_FOUND when the file does not exist.
absl::StatusOr<std::string> ReadFileToString(const std::string& path);
// Appends `contents` to `path` (created if missing): one row of a CSV log.
absl::Status AppendToFile(const std::string& path, absl::string_view contents);
// mkdir -p.
absl::Status MakeDirectories(const std::string& path);

}  // namespace crowdrl

#endif  // CROWDRL_COMMON_FILES_H_
