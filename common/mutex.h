// A mutex that both of this project's race checkers understand.
//
// Clang's -Wthread-safety reads the annotations (ABSL_GUARDED_BY on members,
// ABSL_EXCLUSIVE_LOCKS_REQUIRED on helpers); ThreadSanitizer sees the lock
// through the pthread calls of std::mutex. absl::Mutex would give the first
// only: Debian's libabsl is not built with TSan, so TSan cannot see its lock
// and unlock and reports every guarded access as a race
// (docs/development.md, "Locks").
//
// Waits are on a condition, as with absl::Mutex::Await: every unlock wakes
// the waiters, which re-check their conditions, so no code needs to remember
// to notify after changing guarded state.
#ifndef CROWDRL_COMMON_MUTEX_H_
#define CROWDRL_COMMON_MUTEX_H_

#include <chrono>
#include <condition_variable>
#include <mutex>

#include "absl/base/thread_annotations.h"

namespace crowdrl {

class ABSL_LOCKABLE Mutex {
 public:
  Mutex() = default;
  Mutex(const Mutex&) = delete;
  Mutex& operator=(const Mutex&) = delete;

  void Lock() ABSL_EXCLUSIVE_LOCK_FUNCTION() { mu_.lock(); }
  void Unlock() ABSL_UNLOCK_FUNCTION() {
    // Notified before the unlock, so a waiter that wakes and destroys the
    // object holding this mutex cannot race the notification.
    changed_.notify_all();
    mu_.unlock();
  }

  // With the lock held: waits until `ready()` (called with the lock held) is
  // true, or `timeout` has passed. Returns ready(). `timeout` must be finite
  // (it is added to the clock): callers that wait long loop in slices.
  template <typename Ready, typename Rep, typename Period>
  bool AwaitWithTimeout(Ready ready, std::chrono::duration<Rep, Period> timeout)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(this) {
    std::unique_lock<std::mutex> lock(mu_, std::adopt_lock);
    const bool result = changed_.wait_for(lock, timeout, ready);
    lock.release();  // still held: the caller's guard unlocks it
    return result;
  }

 private:
  std::mutex mu_;
  std::condition_variable changed_;
};

// Holds a Mutex for its scope.
class ABSL_SCOPED_LOCKABLE MutexLock {
 public:
  explicit MutexLock(Mutex* mu) ABSL_EXCLUSIVE_LOCK_FUNCTION(mu) : mu_(mu) { mu_->Lock(); }
  ~MutexLock() ABSL_UNLOCK_FUNCTION() { mu_->Unlock(); }
  MutexLock(const MutexLock&) = delete;
  MutexLock& operator=(const MutexLock&) = delete;

 private:
  Mutex* const mu_;
};

}  // namespace crowdrl

#endif  // CROWDRL_COMMON_MUTEX_H_
