// Who may talk to the learner: optional TLS (server certificate), mutual TLS
// (client certificates signed by a given CA) and an optional shared token
// sent as "authorization: Bearer <token>" with every call. Both sides load
// PEM files here; the learner checks each call with CheckCall. Everything is
// off by default (plaintext, no token) and the learner listens on loopback
// unless told otherwise. docs/reliability.md has the how-to.
#ifndef CROWDRL_COMMON_SECURITY_H_
#define CROWDRL_COMMON_SECURITY_H_

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "common/protocol.h"
#include "common/security_files.h"

namespace crowdrl {

// Metadata key of the shared token (value "Bearer <token>").
inline constexpr char kAuthMetadataKey[] = "authorization";

struct ServerSecurity {
  std::shared_ptr<grpc::ServerCredentials> credentials;  // never null
  bool tls = false;
  bool require_client_certificate = false;
  std::string token;  // empty: no token needed
  // e.g. "TLS, client certificates, shared token" or "plaintext".
  std::string Describe() const;
};

struct ClientSecurity {
  std::shared_ptr<grpc::ChannelCredentials> credentials;  // never null
  bool tls = false;
  std::string token;
  std::string server_name;
  // Adds the token to a call.
  void Apply(grpc::ClientContext* context) const;
  // Adds the server-name override to channel arguments.
  void Apply(grpc::ChannelArguments* args) const;
};

// INVALID_ARGUMENT / NOT_FOUND naming the flag and file for missing or
// inconsistent files (a key without a certificate, mTLS without TLS, an empty
// token file).
absl::StatusOr<ServerSecurity> LoadServerSecurity(const SecurityFiles& files);
absl::StatusOr<ClientSecurity> LoadClientSecurity(const SecurityFiles& files);

// OK, or UNAUTHENTICATED whose message starts with one of kAuthFailureReasons
// and ':'.
absl::Status CheckCall(const ServerSecurity& security, const grpc::ServerContextBase& context);

}  // namespace crowdrl

#endif  // CROWDRL_COMMON_SECURITY_H_
