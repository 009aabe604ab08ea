#include "actor/weights_mailbox.h"

#include <algorithm>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "common/protocol.h"

namespace crowdrl::actor {

absl::StatusOr<bool> WeightsAssembler::Add(const v1::PolicyWeights& message) {
  if (message.part() == 0) {
    bytes_.clear();
    version_ = message.policy_version();
    next_part_ = 0;
    num_parts_ = message.num_parts();
  }
  if (message.policy_version() != version_ || message.part() != next_part_ ||
      message.num_parts() != num_parts_ || num_parts_ < 1 ||
      static_cast<size_t>(num_parts_) > kMaxWeightsBytes / kWeightsPartBytes ||
      message.data().size() > kWeightsPartBytes) {
    return absl::DataLossError(absl::StrCat(
        "weights part ", message.part(), " of ", message.num_parts(), " (", message.data().size(),
        " bytes) of version ", message.policy_version(),
        " out of order, inconsistent or beyond the limits (parts of <= ", kWeightsPartBytes,
        " bytes, <= ", kMaxWeightsBytes, " bytes in all)"));
  }
  bytes_ += message.data();
  ++next_part_;
  return next_part_ == num_parts_;
}

void WeightsMailbox::Reset() {
  MutexLock lock(&mu_);
  version_ = -1;
  bytes_.clear();
  done_ = broken_ = false;
  why_.clear();
}

void WeightsMailbox::Publish(int64_t version, std::string bytes) {
  MutexLock lock(&mu_);
  version_ = version;
  bytes_ = std::move(bytes);
}

void WeightsMailbox::MarkDone() {
  MutexLock lock(&mu_);
  done_ = true;
}

void WeightsMailbox::MarkBroken(std::string why) {
  MutexLock lock(&mu_);
  if (done_) return;
  broken_ = true;
  why_ = std::move(why);
}

void WeightsMailbox::Poke() {
  MutexLock lock(&mu_);
  pokes_ += 1;  // releasing the lock re-evaluates the waiters' conditions
}

WeightsMailbox::Wake WeightsMailbox::Wait(const std::function<bool(int64_t)>& ready,
                                          absl::Duration timeout,
                                          const std::function<bool()>& stop) {
  const absl::Time deadline = absl::Now() + timeout;
  MutexLock lock(&mu_);
  const auto woken = [&]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
    return done_ || broken_ || (version_ >= 0 && ready(version_));
  };
  while (!woken()) {
    if (stop()) return Wake::kStopped;
    const absl::Time now = absl::Now();
    if (now >= deadline) return Wake::kTimeout;
    const absl::Duration wait = std::min(deadline - now, absl::Milliseconds(100));
    mu_.AwaitWithTimeout(woken, absl::ToChronoNanoseconds(wait));
  }
  if (done_) return Wake::kDone;
  if (broken_) return Wake::kBroken;
  return Wake::kReady;
}

int64_t WeightsMailbox::TakeIfNewer(int64_t have, std::string* bytes) {
  MutexLock lock(&mu_);
  if (version_ <= have) return -1;
  bytes->swap(bytes_);
  bytes_.clear();
  return version_;
}

std::string WeightsMailbox::why() const {
  MutexLock lock(&mu_);
  return why_;
}

}  // namespace crowdrl::actor
