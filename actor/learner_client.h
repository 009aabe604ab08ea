// The actor's side of the Learner service (proto/crowdrl/v1/learner.proto):
// the channel (message limits, keepalive, TLS), Register with its outcome
// sorted into what the actor does next, the weights watch feeding a
// WeightsMailbox, and opening the trajectory stream of a lease.
#ifndef CROWDRL_ACTOR_LEARNER_CLIENT_H_
#define CROWDRL_ACTOR_LEARNER_CLIENT_H_

#include <grpcpp/grpcpp.h>

#include <cstdint>
#include <memory>
#include <string>

#include "actor/weights_mailbox.h"
#include "common/security.h"
#include "crowdrl/v1/learner.grpc.pb.h"

namespace crowdrl::actor {

using TrajectoryStream = grpc::ClientReaderWriter<v1::TrajectoryChunk, v1::ChunkAck>;

// How a registration ended.
struct Registration {
  enum Outcome {
    kLeased,           // `lease` is valid
    kTrainingDone,     // FAILED_PRECONDITION: the run is over
    kUnauthenticated,  // the credentials were refused: retrying cannot help
    kRefused,          // INVALID_ARGUMENT: retrying cannot change it either
    kFailed,           // anything else: retry after a backoff
  };
  Outcome outcome = kFailed;
  v1::Lease lease;
  std::string why;  // for everything but kLeased
};

class LearnerClient {
 public:
  // A channel to `address` with the run's message limit, keepalive pings and
  // the security's credentials.
  static std::shared_ptr<grpc::Channel> MakeChannel(const std::string& address,
                                                    const ClientSecurity& security,
                                                    int64_t max_message_bytes);

  // `security` must outlive the client.
  LearnerClient(std::shared_ptr<grpc::Channel> channel, const ClientSecurity* security);

  Registration Register(const v1::RegisterRequest& request, double timeout_s);

  // Reads WatchPolicy for `slot` into `mailbox` until the stream ends, the
  // learner says the run is done, or `context` (credentials are set on it) is
  // cancelled; a protocol error cancels the call. Blocks: run it on its own
  // thread.
  void WatchWeights(grpc::ClientContext* context, int slot, WeightsMailbox* mailbox);

  // Opens StreamTrajectories for `lease_id` (credentials and the lease
  // metadata set on `context`, which must outlive the stream).
  std::unique_ptr<TrajectoryStream> OpenTrajectories(grpc::ClientContext* context,
                                                     int64_t lease_id);

 private:
  std::unique_ptr<v1::Learner::Stub> stub_;
  const ClientSecurity* security_;
};

}  // namespace crowdrl::actor

#endif  // CROWDRL_ACTOR_LEARNER_CLIENT_H_
