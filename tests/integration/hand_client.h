// A hand-written gRPC client of the Learner service for the integration
// tests: registers like an actor, waits for versions and sends chunks built
// by hand (well-formed zeros, then spoiled one field at a time).
#ifndef CROWDRL_TESTS_INTEGRATION_HAND_CLIENT_H_
#define CROWDRL_TESTS_INTEGRATION_HAND_CLIENT_H_

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "common/tensor_codec.h"
#include "config/env_params.h"
#include "crowdrl/v1/learner.grpc.pb.h"
#include "env/crowd_env.h"
#include "tests/tensor_fill.h"
#include "tests/test_util.h"

namespace crowdrl::testing {

// The last 4000 characters of a log file, for failure messages.
inline std::string Tail(const std::string& path) {
  if (!std::filesystem::exists(path)) return "(no " + path + ")";
  const std::string text = ReadFileOrDie(path);
  return text.size() > 4000 ? text.substr(text.size() - 4000) : text;
}

// The learner's HOST:PORT once <run_dir>/learner.address exists; "" after
// timeout_s.
inline std::string WaitForLearnerAddress(const std::string& run_dir, double timeout_s = 60) {
  const std::string path = run_dir + "/learner.address";
  if (!WaitFor([&] { return std::filesystem::exists(path); }, timeout_s)) return "";
  std::string address = ReadFileOrDie(path);
  address.erase(address.find_last_not_of("\n") + 1);
  return address;
}

// A client that registers like an actor and sends chunks by hand.
class HandClient {
 public:
  explicit HandClient(const std::string& address)
      : HandClient(grpc::CreateChannel(address, grpc::InsecureChannelCredentials())) {}
  explicit HandClient(std::shared_ptr<grpc::Channel> channel)
      : stub_(v1::Learner::NewStub(std::move(channel))) {}

  // Metadata added to every call (e.g. the token).
  void AddMetadata(const std::string& key, const std::string& value) {
    metadata_.emplace_back(key, value);
  }
  void Prepare(grpc::ClientContext* context, double timeout_s = 10) const {
    context->set_deadline(std::chrono::system_clock::now() +
                          std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000)));
    for (const auto& [key, value] : metadata_) context->AddMetadata(key, value);
  }

  grpc::Status Register(v1::Lease* lease, const std::string& actor_id = "hand-client") {
    grpc::ClientContext context;
    Prepare(&context);
    v1::RegisterRequest request;
    request.set_actor_id(actor_id);
    return stub_->Register(&context, request, lease);
  }

  // Waits until the learner publishes at least `version`.
  bool WaitForVersion(int64_t version, double timeout_s) {
    grpc::ClientContext context;
    Prepare(&context, timeout_s);
    v1::WatchPolicyRequest request;
    request.set_have_version(-1);
    auto reader = stub_->WatchPolicy(&context, request);
    v1::PolicyWeights w;
    bool reached = false;
    while (reader->Read(&w)) {
      if (w.policy_version() >= version && w.part() + 1 == w.num_parts()) {
        reached = true;
        break;
      }
    }
    context.TryCancel();
    reader->Finish();
    return reached;
  }

  v1::Learner::Stub* stub() { return stub_.get(); }

 private:
  std::unique_ptr<v1::Learner::Stub> stub_;
  std::vector<std::pair<std::string, std::string>> metadata_;
};

// A well-formed chunk of zeros for the lease (T x K x D of the run).
inline v1::TrajectoryChunk ZeroChunk(const v1::Lease& lease, int64_t sequence, int64_t version) {
  const v1::RunConfig& c = lease.config();
  const int64_t t = c.ppo().num_steps(), k = lease.num_envs();
  const int64_t d = env::CrowdEnv::ObservationSize(ToEnvParams(c.env()));
  const int64_t g = 128;  // lite GRU
  v1::TrajectoryChunk chunk;
  chunk.set_actor_slot(lease.actor_slot());
  chunk.set_lease_id(lease.lease_id());
  chunk.set_sequence(sequence);
  chunk.set_policy_version(version);
  const auto zeros = [](const std::vector<int64_t>& shape, v1::Tensor* out) {
    FillFloatTensor(shape, 0.0f, out);
  };
  zeros({t, k, d}, chunk.mutable_observations());
  zeros({t, k}, chunk.mutable_starts());
  zeros({k, g}, chunk.mutable_initial_hidden());
  zeros({t, k, 2}, chunk.mutable_actions());
  zeros({t, k}, chunk.mutable_log_probs());
  zeros({t, k}, chunk.mutable_values());
  zeros({t, k}, chunk.mutable_rewards());
  zeros({t, k}, chunk.mutable_dones());
  zeros({k}, chunk.mutable_bootstrap_value());
  zeros({k, d}, chunk.mutable_bootstrap_observation());
  return chunk;
}

}  // namespace crowdrl::testing

#endif  // CROWDRL_TESTS_INTEGRATION_HAND_CLIENT_H_
