// Weights from the WatchPolicy stream to the session loop.
//
// WeightsAssembler puts the parts of one version back together and checks
// them: a learner sending parts out of order, inconsistent ones, or more than
// kMaxWeightsBytes is broken or hostile, and the stream is dropped.
// WeightsMailbox holds the newest complete version (older ones are
// overwritten, never queued) and whether the stream said the run is done or
// ended without saying so. Neither touches the network or LibTorch
// (tests/actor/weights_mailbox_test.cc).
#ifndef CROWDRL_ACTOR_WEIGHTS_MAILBOX_H_
#define CROWDRL_ACTOR_WEIGHTS_MAILBOX_H_

#include <cstdint>
#include <functional>
#include <string>

#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "common/mutex.h"
#include "crowdrl/v1/learner.pb.h"

namespace crowdrl::actor {

class WeightsAssembler {
 public:
  // Feeds one weights message (not training_done). True when it completed a
  // version (then version() and TakeBytes()); an error when it does not fit
  // the parts before it or the limits of common/protocol.h.
  absl::StatusOr<bool> Add(const v1::PolicyWeights& message);
  int64_t version() const { return version_; }
  std::string TakeBytes() { return std::move(bytes_); }

 private:
  std::string bytes_;
  int64_t version_ = -1;
  int next_part_ = 0;
  int num_parts_ = 0;
};

class WeightsMailbox {
 public:
  enum class Wake { kReady, kDone, kBroken, kTimeout, kStopped };

  // A new session: empty, neither done nor broken.
  void Reset();
  void Publish(int64_t version, std::string bytes);
  void MarkDone();
  // The stream ended; ignored once done (the run finished, which ends it).
  void MarkBroken(std::string why);
  // Wakes a waiter to re-check `ready` (something outside changed).
  void Poke();

  // Waits until done, broken, or weights are there and `ready(version)`
  // says they are what the caller needs; kTimeout after `timeout`, kStopped
  // when `stop()` turns true (both checked every 100 ms). Done and broken
  // win over ready weights.
  Wake Wait(const std::function<bool(int64_t version)>& ready, absl::Duration timeout,
            const std::function<bool()>& stop);
  // Moves the weights out when they are newer than `have`; returns their
  // version, or -1 (and leaves `bytes` alone) when they are not.
  int64_t TakeIfNewer(int64_t have, std::string* bytes);
  std::string why() const;

 private:
  mutable Mutex mu_;
  int64_t version_ ABSL_GUARDED_BY(mu_) = -1;
  std::string bytes_ ABSL_GUARDED_BY(mu_);
  bool done_ ABSL_GUARDED_BY(mu_) = false;
  bool broken_ ABSL_GUARDED_BY(mu_) = false;
  std::string why_ ABSL_GUARDED_BY(mu_);
  int64_t pokes_ ABSL_GUARDED_BY(mu_) = 0;
};

}  // namespace crowdrl::actor

#endif  // CROWDRL_ACTOR_WEIGHTS_MAILBOX_H_
