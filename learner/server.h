// The Learner gRPC service (proto/crowdrl/v1/learner.proto) on the callback
// API, plus grpc.health.v1.Health. The handlers only talk to a LearnerHub;
// all training happens on the learner loop's thread.
#ifndef CROWDRL_LEARNER_SERVER_H_
#define CROWDRL_LEARNER_SERVER_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "common/protocol.h"
#include "learner/hub.h"

namespace crowdrl {
struct ServerSecurity;
}  // namespace crowdrl

namespace grpc {
class Server;
}  // namespace grpc

namespace crowdrl::learner {

class LearnerServer {
 public:
  // Listens on `address` (HOST:PORT; port 0 picks a free one) with the
  // message-size limit of hub->options().config.distributed(). Every Learner
  // call passes CheckCall(*security) or ends UNAUTHENTICATED (counted by the
  // hub); null: plaintext, no checks. The health service is always open (for
  // probes). `security` must outlive the server.
  static absl::StatusOr<std::unique_ptr<LearnerServer>> Start(const std::string& address,
                                                              LearnerHub* hub,
                                                              const ServerSecurity* security);
  ~LearnerServer();

  int port() const { return port_; }
  // Marks the service NOT_SERVING, ends open calls after `grace_s` and stops.
  void Shutdown(double grace_s);

 private:
  class Service;
  LearnerServer() = default;
  std::unique_ptr<Service> service_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
};

}  // namespace crowdrl::learner

#endif  // CROWDRL_LEARNER_SERVER_H_
