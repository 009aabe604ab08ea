// Exclusive advisory locks (flock) on files: a learner holds one on its run
// directory, a grid process one on each cell it runs. The descriptor is
// close-on-exec, so processes the holder starts do not keep the lock.
#ifndef CROWDRL_COMMON_FILE_LOCK_H_
#define CROWDRL_COMMON_FILE_LOCK_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"

namespace crowdrl {

class FileLock {
 public:
  // Creates `path` if needed and takes the lock without waiting;
  // FailedPrecondition when another process (or descriptor) holds it.
  static absl::StatusOr<std::unique_ptr<FileLock>> TryAcquire(const std::string& path);
  ~FileLock();
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  explicit FileLock(int fd) : fd_(fd) {}
  int fd_;
};

// True when someone holds the lock on `path` (false when it does not exist).
bool FileLockHeld(const std::string& path);

}  // namespace crowdrl

#endif  // CROWDRL_COMMON_FILE_LOCK_H_
