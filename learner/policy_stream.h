// The server side of one WatchPolicy call: a reactor that sends the newest
// published weights in parts of kWeightsPartBytes, skips versions that were
// superseded while it was sending, and finishes after training_done. One
// part is in flight at a time, so a client that never reads pins at most one
// part (LearnerServer caps the number of such calls).
#ifndef CROWDRL_LEARNER_POLICY_STREAM_H_
#define CROWDRL_LEARNER_POLICY_STREAM_H_

#include <grpcpp/support/server_callback.h>

#include <cstdint>

#include "crowdrl/v1/learner.pb.h"
#include "learner/hub.h"

namespace crowdrl::learner {

// A new reactor registered as a watcher of `hub` (it removes itself and is
// deleted when the call is done). `have_version`: the version the client
// already holds; only newer ones are sent.
grpc::ServerWriteReactor<v1::PolicyWeights>* NewPolicyStream(LearnerHub* hub,
                                                             int64_t have_version);

}  // namespace crowdrl::learner

#endif  // CROWDRL_LEARNER_POLICY_STREAM_H_
