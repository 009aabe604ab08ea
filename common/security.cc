#include "common/security.h"

#include <grpcpp/security/credentials.h>
#include <grpcpp/security/server_credentials.h>

#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "common/files.h"
#include "common/protocol.h"
#include "common/status_macros.h"

namespace crowdrl {
namespace {

constexpr char kBearer[] = "Bearer ";

// The contents of a PEM file given by --<flag>; empty path: empty.
absl::StatusOr<std::string> ReadPem(const std::string& path, const char* flag) {
  if (path.empty()) return std::string();
  absl::StatusOr<std::string> text = ReadFileToString(path);
  if (!text.ok()) {
    return absl::Status(text.status().code(),
                        absl::StrCat("--", flag, ": ", text.status().message()));
  }
  if (!absl::StrContains(*text, "-----BEGIN ")) {
    return absl::InvalidArgumentError(
        absl::StrCat("--", flag, ": ", path, " is not a PEM file (no -----BEGIN line)"));
  }
  return text;
}

// The three PEM files of `files` (empty where not given).
struct Pems {
  std::string cert, key, ca;
};
absl::StatusOr<Pems> ReadPems(const SecurityFiles& files) {
  Pems out;
  CROWDRL_ASSIGN_OR_RETURN(out.cert, ReadPem(files.cert, "tls_cert"));
  CROWDRL_ASSIGN_OR_RETURN(out.key, ReadPem(files.key, "tls_key"));
  CROWDRL_ASSIGN_OR_RETURN(out.ca, ReadPem(files.ca, "tls_ca"));
  return out;
}

absl::StatusOr<std::string> ReadToken(const std::string& path) {
  if (path.empty()) return std::string();
  absl::StatusOr<std::string> text = ReadFileToString(path);
  if (!text.ok()) {
    return absl::Status(text.status().code(),
                        absl::StrCat("--auth_token_file: ", text.status().message()));
  }
  const std::string token(absl::StripAsciiWhitespace(*text));
  if (token.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("--auth_token_file: ", path, " holds no token"));
  }
  for (char c : token) {
    // HTTP/2 header values: visible ASCII only.
    if (c < 0x21 || c > 0x7e) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--auth_token_file: ", path, ": the token must be one word of visible ASCII"));
    }
  }
  return token;
}

// Compares in time that depends only on the lengths.
bool ConstantTimeEquals(absl::string_view a, absl::string_view b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  const size_t n = std::min(a.size(), b.size());
  for (size_t i = 0; i < n; ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

}  // namespace

std::string ServerSecurity::Describe() const {
  std::vector<std::string> parts;
  parts.push_back(tls ? "TLS" : "plaintext");
  if (require_client_certificate) parts.push_back("client certificates");
  if (!token.empty()) parts.push_back("shared token");
  return absl::StrJoin(parts, ", ");
}

absl::StatusOr<ServerSecurity> LoadServerSecurity(const SecurityFiles& files) {
  ServerSecurity out;
  if (files.cert.empty() != files.key.empty()) {
    return absl::InvalidArgumentError("--tls_cert and --tls_key go together");
  }
  if (!files.ca.empty() && files.cert.empty()) {
    return absl::InvalidArgumentError(
        "--tls_ca (client certificates) needs TLS: pass --tls_cert and --tls_key too");
  }
  if (!files.server_name.empty()) {
    return absl::InvalidArgumentError("--tls_server_name is an actor flag");
  }
  CROWDRL_ASSIGN_OR_RETURN(out.token, ReadToken(files.token));
  if (files.cert.empty()) {
    out.credentials = grpc::InsecureServerCredentials();
    return out;
  }
  CROWDRL_ASSIGN_OR_RETURN(const Pems pems, ReadPems(files));
  // Client certificates are requested and, when sent, verified against the
  // CA; a client that sends none is let through the handshake and refused
  // per call (UNAUTHENTICATED, counted) by CheckCall.
  grpc::SslServerCredentialsOptions options(
      pems.ca.empty() ? GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE
                      : GRPC_SSL_REQUEST_CLIENT_CERTIFICATE_AND_VERIFY);
  options.pem_root_certs = pems.ca;
  options.pem_key_cert_pairs.push_back({pems.key, pems.cert});
  out.credentials = grpc::SslServerCredentials(options);
  out.tls = true;
  out.require_client_certificate = !pems.ca.empty();
  return out;
}

absl::StatusOr<ClientSecurity> LoadClientSecurity(const SecurityFiles& files) {
  ClientSecurity out;
  if (files.cert.empty() != files.key.empty()) {
    return absl::InvalidArgumentError("--tls_cert and --tls_key go together");
  }
  if (files.ca.empty() && (!files.cert.empty() || !files.server_name.empty())) {
    return absl::InvalidArgumentError(
        "--tls_cert / --tls_server_name need TLS: pass --tls_ca, the CA of the learner's "
        "certificate");
  }
  CROWDRL_ASSIGN_OR_RETURN(out.token, ReadToken(files.token));
  out.server_name = files.server_name;
  if (files.ca.empty()) {
    out.credentials = grpc::InsecureChannelCredentials();
    return out;
  }
  CROWDRL_ASSIGN_OR_RETURN(const Pems pems, ReadPems(files));
  grpc::SslCredentialsOptions options;
  options.pem_root_certs = pems.ca;
  options.pem_cert_chain = pems.cert;
  options.pem_private_key = pems.key;
  out.credentials = grpc::SslCredentials(options);
  out.tls = true;
  return out;
}

void ClientSecurity::Apply(grpc::ClientContext* context) const {
  if (!token.empty()) context->AddMetadata(kAuthMetadataKey, absl::StrCat(kBearer, token));
}

void ClientSecurity::Apply(grpc::ChannelArguments* args) const {
  if (!server_name.empty()) args->SetSslTargetNameOverride(server_name);
}

absl::Status CheckCall(const ServerSecurity& security, const grpc::ServerContextBase& context) {
  if (security.require_client_certificate) {
    const std::shared_ptr<const grpc::AuthContext> auth = context.auth_context();
    if (auth == nullptr || !auth->IsPeerAuthenticated()) {
      return Refusal(absl::StatusCode::kUnauthenticated, AuthFailure::kNoClientCertificate,
                     "this learner accepts only clients with a certificate signed by its "
                     "--tls_ca");
    }
  }
  if (security.token.empty()) return absl::OkStatus();
  const auto& metadata = context.client_metadata();
  const auto it = metadata.find(kAuthMetadataKey);
  if (it == metadata.end()) {
    return Refusal(absl::StatusCode::kUnauthenticated, AuthFailure::kMissingToken,
                   "this learner needs the shared token (--auth_token_file)");
  }
  const absl::string_view value(it->second.data(), it->second.size());
  if (!absl::StartsWith(value, kBearer) ||
      !ConstantTimeEquals(value.substr(sizeof(kBearer) - 1), security.token)) {
    return Refusal(absl::StatusCode::kUnauthenticated, AuthFailure::kBadToken,
                   "the shared token does not match");
  }
  return absl::OkStatus();
}

}  // namespace crowdrl
