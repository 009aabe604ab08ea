#include "learner/policy_stream.h"

#include <grpcpp/support/status.h>

#include <algorithm>
#include <memory>

#include "absl/base/thread_annotations.h"
#include "common/mutex.h"
#include "common/protocol.h"

namespace crowdrl::learner {
namespace {

// WatchPolicy: sends the newest version in parts; versions that came while it
// was sending are skipped; after training_done it finishes.
class PolicyStream final : public grpc::ServerWriteReactor<v1::PolicyWeights>,
                           public WeightsWatcher {
 public:
  PolicyStream(LearnerHub* hub, int64_t have_version) : hub_(hub), sent_version_(have_version) {
    hub_->AddWatcher(this);
  }

  void Offer(std::shared_ptr<const PublishedWeights> weights) override {
    mu_.Lock();
    if (weights->version <= sent_version_) {
      mu_.Unlock();
      return;
    }
    next_ = std::move(weights);
    StartNextUnlessWriting();
  }
  void OfferDone() override {
    mu_.Lock();
    done_ = true;
    StartNextUnlessWriting();
  }
  void OnWriteDone(bool ok) override {
    mu_.Lock();
    writing_ = false;
    if (!ok) failed_ = true;
    StartNext();
  }
  void OnCancel() override {
    mu_.Lock();
    cancelled_ = true;
    StartNextUnlessWriting();
  }
  void OnDone() override {
    hub_->RemoveWatcher(this);
    delete this;
  }

 private:
  // Called with mu_ held; release it (before calling into gRPC).
  void StartNextUnlessWriting() ABSL_UNLOCK_FUNCTION(mu_) {
    if (writing_) {
      mu_.Unlock();
      return;
    }
    StartNext();
  }
  void StartNext() ABSL_UNLOCK_FUNCTION(mu_) {
    if (finished_) {
      mu_.Unlock();
      return;
    }
    if (cancelled_ || failed_) {
      FinishLocked(grpc::Status::CANCELLED);
      return;
    }
    if (sending_ == nullptr && next_ != nullptr) {
      sending_ = std::move(next_);
      next_ = nullptr;
      part_ = 0;
    }
    if (sending_ != nullptr) {
      const size_t size = sending_->bytes.size();
      const int parts = static_cast<int>(std::max<size_t>(1, (size + kWeightsPartBytes - 1) /
                                                                 kWeightsPartBytes));
      message_.Clear();
      message_.set_policy_version(sending_->version);
      message_.set_part(part_);
      message_.set_num_parts(parts);
      message_.set_data(sending_->bytes.substr(part_ * kWeightsPartBytes, kWeightsPartBytes));
      if (++part_ == parts) {
        sent_version_ = sending_->version;
        sending_ = nullptr;
      }
      writing_ = true;
      mu_.Unlock();
      StartWrite(&message_);
      return;
    }
    if (done_ && !done_sent_) {
      done_sent_ = true;
      message_.Clear();
      message_.set_policy_version(sent_version_);
      message_.set_training_done(true);
      writing_ = true;
      mu_.Unlock();
      StartWrite(&message_);
      return;
    }
    if (done_sent_) {
      FinishLocked(grpc::Status::OK);
      return;
    }
    mu_.Unlock();
  }
  void FinishLocked(const grpc::Status& status) ABSL_UNLOCK_FUNCTION(mu_) {
    finished_ = true;
    mu_.Unlock();
    Finish(status);
  }

  LearnerHub* const hub_;
  Mutex mu_;
  int64_t sent_version_ ABSL_GUARDED_BY(mu_);
  // The newest version not yet started.
  std::shared_ptr<const PublishedWeights> next_ ABSL_GUARDED_BY(mu_);
  // The version whose parts are going out.
  std::shared_ptr<const PublishedWeights> sending_ ABSL_GUARDED_BY(mu_);
  int part_ ABSL_GUARDED_BY(mu_) = 0;
  v1::PolicyWeights message_ ABSL_GUARDED_BY(mu_);  // the write in flight
  bool writing_ ABSL_GUARDED_BY(mu_) = false;
  bool done_ ABSL_GUARDED_BY(mu_) = false;
  bool done_sent_ ABSL_GUARDED_BY(mu_) = false;
  bool cancelled_ ABSL_GUARDED_BY(mu_) = false;
  bool failed_ ABSL_GUARDED_BY(mu_) = false;
  bool finished_ ABSL_GUARDED_BY(mu_) = false;
};

}  // namespace

grpc::ServerWriteReactor<v1::PolicyWeights>* NewPolicyStream(LearnerHub* hub,
                                                             int64_t have_version) {
  return new PolicyStream(hub, have_version);
}

}  // namespace crowdrl::learner
