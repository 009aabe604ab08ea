// Who may connect, with real processes and certificates made by
// scripts/make_certs.sh (the docs' how-to): a learner with TLS, client
// certificates and a shared token refuses every client that lacks one of
// them — UNAUTHENTICATED and counted by reason when the call reaches it, a
// failed handshake (UNAVAILABLE) when the certificate is from another CA —
// and trains with an actor that has all three.
#include <grpcpp/grpcpp.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "common/protocol.h"
#include "gtest/gtest.h"
#include "tests/integration/hand_client.h"
#include "tests/integration/run_files.h"
#include "tests/test_util.h"

namespace crowdrl::testing {
namespace {

namespace fs = std::filesystem;

// scripts/make_certs.sh DIR; false when openssl failed.
bool MakeCerts(const std::string& dir) {
  std::string output;
  const int rc = RunProgram({"bash", SourcePath("scripts/make_certs.sh"), dir}, "", &output);
  EXPECT_EQ(rc, 0) << output;
  return rc == 0 && fs::exists(dir + "/actor.pem");
}

struct ClientCredentials {
  std::string ca;           // empty: plaintext
  std::string cert, key;    // client certificate (optional)
  std::string token;        // empty: none
  std::string server_name;  // override (optional)
};

HandClient Client(const std::string& address, const ClientCredentials& c) {
  grpc::ChannelArguments args;
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (!c.ca.empty()) {
    grpc::SslCredentialsOptions options;
    options.pem_root_certs = ReadFileOrDie(c.ca);
    if (!c.cert.empty()) {
      options.pem_cert_chain = ReadFileOrDie(c.cert);
      options.pem_private_key = ReadFileOrDie(c.key);
    }
    credentials = grpc::SslCredentials(options);
  }
  if (!c.server_name.empty()) args.SetSslTargetNameOverride(c.server_name);
  HandClient client(grpc::CreateCustomChannel(address, credentials, args));
  if (!c.token.empty()) client.AddMetadata("authorization", "Bearer " + c.token);
  return client;
}

grpc::Status RegisterWith(HandClient& client) {
  v1::Lease lease;
  return client.Register(&lease, "probe");
}

// The status a WatchPolicy call ends with.
grpc::Status Watch(HandClient& client) {
  grpc::ClientContext context;
  client.Prepare(&context, 10);
  v1::WatchPolicyRequest request;
  request.set_have_version(-1);
  auto reader = client.stub()->WatchPolicy(&context, request);
  v1::PolicyWeights w;
  while (reader->Read(&w)) {
    context.TryCancel();
  }
  return reader->Finish();
}

// The status a StreamTrajectories call ends with after one chunk.
grpc::Status Stream(HandClient& client) {
  grpc::ClientContext context;
  client.Prepare(&context, 10);
  context.AddMetadata(kLeaseMetadataKey, "1");
  auto stream = client.stub()->StreamTrajectories(&context);
  stream->Write(v1::TrajectoryChunk());
  v1::ChunkAck ack;
  while (stream->Read(&ack)) {
  }
  return stream->Finish();
}

double AuthCounter(const std::string& page, const std::string& reason) {
  std::smatch m;
  const std::regex re("crowdrl_learner_unauthenticated_total\\{reason=\"" + reason +
                      "\"\\} ([0-9.e+]+)");
  return std::regex_search(page, m, re) ? std::stod(m[1].str()) : -1;
}

TEST(SecurityTest, MutualTlsAndTokenRefuseStrangersAndAdmitTheActor) {
  const std::string dir = MakeTempDir("security");
  const std::string certs = dir + "/certs", rogue = dir + "/rogue";
  ASSERT_TRUE(MakeCerts(certs));
  ASSERT_TRUE(MakeCerts(rogue));  // another CA: its actor.pem is not trusted
  const std::string token = std::string(absl::StripTrailingAsciiWhitespace(
      ReadFileOrDie(certs + "/token")));
  const std::string run = dir + "/run";
  auto learner = ChildProcess::Start(
      {"learner", "--listen=127.0.0.1:0", "--run_dir=" + run, "--tls_cert=" + certs +
       "/learner.pem", "--tls_key=" + certs + "/learner.key", "--tls_ca=" + certs + "/ca.pem",
       "--auth_token_file=" + certs + "/token", "--set", "env.human_num=5", "--set",
       "ppo.epochs=2", "--set", "ppo.total_env_steps=1920", "--set",
       "distributed.envs_per_actor=16"},
      dir + "/learner.log");
  const std::string address = WaitForLearnerAddress(run);
  ASSERT_FALSE(address.empty()) << Tail(dir + "/learner.log");
  EXPECT_TRUE(absl::StrContains(ReadFileOrDie(dir + "/learner.log"),
                                "TLS, client certificates, shared token"));

  const std::string ca = certs + "/ca.pem";
  const std::string cert = certs + "/actor.pem", key = certs + "/actor.key";
  // Plaintext against TLS: no connection at all.
  {
    HandClient plain = Client(address, {});
    EXPECT_EQ(RegisterWith(plain).error_code(), grpc::StatusCode::UNAVAILABLE);
  }
  // A certificate from another CA fails the handshake.
  {
    HandClient stranger =
        Client(address, {ca, rogue + "/actor.pem", rogue + "/actor.key", token, ""});
    EXPECT_EQ(RegisterWith(stranger).error_code(), grpc::StatusCode::UNAVAILABLE);
  }
  // A learner certificate that does not name the host we asked for.
  {
    HandClient misnamed = Client(address, {ca, cert, key, token, "learner.example.org"});
    EXPECT_EQ(RegisterWith(misnamed).error_code(), grpc::StatusCode::UNAVAILABLE);
  }
  // TLS and the token but no client certificate: refused per call.
  {
    HandClient anonymous = Client(address, {ca, "", "", token, ""});
    const grpc::Status s = RegisterWith(anonymous);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_TRUE(absl::StartsWith(s.error_message(), "no_client_certificate")) << s.error_message();
    EXPECT_EQ(Watch(anonymous).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  // The certificate but no token, on each kind of call.
  {
    HandClient tokenless = Client(address, {ca, cert, key, "", ""});
    const grpc::Status s = RegisterWith(tokenless);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_TRUE(absl::StartsWith(s.error_message(), "missing_token")) << s.error_message();
    EXPECT_EQ(Stream(tokenless).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  // A wrong token, from a hand client and from a real actor (which gives up:
  // retrying would not help).
  {
    HandClient wrong = Client(address, {ca, cert, key, token + "x", ""});
    const grpc::Status s = RegisterWith(wrong);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_TRUE(absl::StartsWith(s.error_message(), "bad_token")) << s.error_message();
    std::ofstream(dir + "/wrong_token") << token.substr(1) << "\n";
    const CommandResult actor =
        RunCrowdrl({"actor", "--learner=" + address, "--tls_ca=" + ca, "--tls_cert=" + cert,
                    "--tls_key=" + key, "--auth_token_file=" + dir + "/wrong_token"},
                   60);
    EXPECT_EQ(actor.exit_code, 1) << actor.err;
    EXPECT_TRUE(absl::StrContains(actor.err, "refused this actor's credentials: bad_token"))
        << actor.err;
  }
  // Every refusal that reached the learner is counted by reason.
  std::string metrics_address = ReadFileOrDie(run + "/metrics.address");
  metrics_address.erase(metrics_address.find_last_not_of("\n") + 1);
  std::optional<std::string> page;
  ASSERT_TRUE(WaitFor(
      [&] {
        page = HttpGet(metrics_address, "/metrics");
        return page.has_value() && AuthCounter(*page, "bad_token") >= 2;
      },
      10));
  EXPECT_EQ(AuthCounter(*page, "no_client_certificate"), 2);
  EXPECT_EQ(AuthCounter(*page, "missing_token"), 2);
  EXPECT_EQ(AuthCounter(*page, "bad_token"), 2);
  // No stranger got a lease.
  EXPECT_EQ(ReadCurves(run).size(), 0u);

  // The actor with all three trains the run to its end.
  const CommandResult actor = RunCrowdrl(
      {"actor", "--learner=" + address, "--tls_ca=" + ca, "--tls_cert=" + cert,
       "--tls_key=" + key, "--auth_token_file=" + certs + "/token",
       "--out=" + dir + "/actor.json"},
      180);
  EXPECT_EQ(actor.exit_code, 0) << actor.err;
  ASSERT_EQ(learner->Wait(60), std::optional<int>(0)) << Tail(dir + "/learner.log");
  const auto summary = ReadJson(run + "/summary.json");
  EXPECT_EQ(Num(summary, "updates"), 4);
  EXPECT_EQ(Num(summary, "leases_granted"), 1);
  EXPECT_EQ(Num(Field(summary, "unauthenticated"), "missing_token"), 2);
  EXPECT_TRUE(Field(ReadJson(dir + "/actor.json"), "training_done").bool_value());
}

TEST(SecurityTest, ServerTlsWithTokenAndBadCredentialFlags) {
  const std::string dir = MakeTempDir("security_tls");
  const std::string certs = dir + "/certs";
  ASSERT_TRUE(MakeCerts(certs));
  const std::string run = dir + "/run";
  // TLS without client certificates: the CA and the token are enough.
  auto learner = ChildProcess::Start(
      {"learner", "--listen=127.0.0.1:0", "--run_dir=" + run,
       "--tls_cert=" + certs + "/learner.pem", "--tls_key=" + certs + "/learner.key",
       "--auth_token_file=" + certs + "/token", "--set", "env.human_num=5", "--set",
       "ppo.epochs=2", "--set", "ppo.total_env_steps=960", "--set",
       "distributed.envs_per_actor=16"},
      dir + "/learner.log");
  const std::string address = WaitForLearnerAddress(run);
  ASSERT_FALSE(address.empty()) << Tail(dir + "/learner.log");
  const CommandResult actor =
      RunCrowdrl({"actor", "--learner=" + address, "--tls_ca=" + certs + "/ca.pem",
                  "--tls_server_name=localhost", "--auth_token_file=" + certs + "/token"},
                 180);
  EXPECT_EQ(actor.exit_code, 0) << actor.err;
  ASSERT_EQ(learner->Wait(60), std::optional<int>(0)) << Tail(dir + "/learner.log");
  EXPECT_EQ(Num(ReadJson(run + "/summary.json"), "updates"), 2);

  // Inconsistent or unreadable credential flags fail at once, naming them.
  std::ofstream(dir + "/empty_token") << "\n";
  std::ofstream(dir + "/not_pem") << "hello\n";
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"learner", "--run_dir=" + dir + "/r1", "--tls_cert=" + certs + "/learner.pem"},
       "--tls_cert and --tls_key go together"},
      {{"learner", "--run_dir=" + dir + "/r2", "--tls_ca=" + certs + "/ca.pem"},
       "--tls_ca (client certificates) needs TLS"},
      {{"learner", "--run_dir=" + dir + "/r3", "--auth_token_file=" + dir + "/empty_token"},
       "holds no token"},
      {{"learner", "--run_dir=" + dir + "/r4", "--tls_cert=" + dir + "/not_pem",
        "--tls_key=" + certs + "/learner.key"},
       "--tls_cert: " + dir + "/not_pem is not a PEM file"},
      {{"actor", "--learner=127.0.0.1:1", "--tls_ca=" + dir + "/missing.pem"},
       "--tls_ca: " + dir + "/missing.pem does not exist"},
      {{"actor", "--learner=127.0.0.1:1", "--tls_cert=" + certs + "/actor.pem",
        "--tls_key=" + certs + "/actor.key"},
       "need TLS: pass --tls_ca"},
  };
  for (const Case& c : cases) {
    const CommandResult r = RunCrowdrl(c.args, 60);
    EXPECT_NE(r.exit_code, 0) << c.message;
    EXPECT_TRUE(absl::StrContains(r.err, c.message)) << c.message << "\n" << r.err;
  }
}

}  // namespace
}  // namespace crowdrl::testing
