// The credential files of a learner or an actor, as given on the command
// line (--tls_cert, --tls_key, --tls_ca, --auth_token_file,
// --tls_server_name). Loaded by common/security.h; kept apart so that option
// structs can hold them without the gRPC headers.
#ifndef CROWDRL_COMMON_SECURITY_FILES_H_
#define CROWDRL_COMMON_SECURITY_FILES_H_

#include <string>

namespace crowdrl {

// Empty = not used.
struct SecurityFiles {
  std::string cert;         // own certificate chain (PEM)
  std::string key;          // its private key (PEM)
  std::string ca;           // learner: CA of client certificates (turns on mTLS);
                            // actor: CA that signed the learner's certificate (turns on TLS)
  std::string token;        // file holding the shared token (one line)
  std::string server_name;  // actor: name to verify in the learner's certificate
                            // (default: the host of --learner)
  bool empty() const {
    return cert.empty() && key.empty() && ca.empty() && token.empty() && server_name.empty();
  }
};

}  // namespace crowdrl

#endif  // CROWDRL_COMMON_SECURITY_FILES_H_
