// Network weights as bytes: the form checkpoints store and the learner
// broadcasts (PolicyWeights). Two parallel lists in a LibTorch archive,
// parameter names and tensors, so a reader checks names and shapes before it
// copies anything: weights of another architecture are refused, never loaded
// half-way.
#ifndef CROWDRL_POLICY_WEIGHTS_H_
#define CROWDRL_POLICY_WEIGHTS_H_

#include <string>

#include <torch/torch.h>

#include "absl/status/status.h"
#include "policy/networks.h"

namespace crowdrl::policy {

// Any module's parameters, the same way (the trajectory predictor uses it).
void WriteModuleWeights(torch::serialize::OutputArchive& archive, torch::nn::Module& net);
absl::Status ReadModuleWeights(const std::string& source,
                               torch::serialize::InputArchive& archive, torch::nn::Module& net);

// Adds "param_names" and "params" to the archive.
void WriteWeights(torch::serialize::OutputArchive& archive, ActorCritic& net);
// Reads them back into `net`. `source` names the origin in errors.
// INVALID_ARGUMENT when the names or shapes differ from the network's.
absl::Status ReadWeights(const std::string& source, torch::serialize::InputArchive& archive,
                         ActorCritic& net);

// The weights alone as one archive's bytes, and back. Corrupt bytes give
// DATA_LOSS; the network is unchanged on any error.
std::string SerializeWeights(ActorCritic& net);
absl::Status DeserializeWeights(const std::string& bytes, ActorCritic& net);

}  // namespace crowdrl::policy

#endif  // CROWDRL_POLICY_WEIGHTS_H_
