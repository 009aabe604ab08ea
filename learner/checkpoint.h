// Checkpoints: one LibTorch archive per file holding the format tag, the
// effective run config (text format), counters, the sampling generator state,
// the network weights and (optionally) the Adam state. Written to a temp file
// and renamed, so a reader never sees a half-written checkpoint; older files
// beyond checkpoint.keep_last are removed. Every failure names the path.
#ifndef CROWDRL_LEARNER_CHECKPOINT_H_
#define CROWDRL_LEARNER_CHECKPOINT_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "crowdrl/v1/config.pb.h"
#include "learner/return_scaler.h"
#include "policy/networks.h"

namespace crowdrl::learner {

struct TrainingCounters {
  int64_t updates = 0;
  int64_t env_steps = 0;
  int64_t policy_version = 0;
};

struct CheckpointContents {
  v1::RunConfig config;
  TrainingCounters counters;
  policy::ActorCritic net{nullptr};
  // ppo.return_scaling's statistics, when the run scales returns.
  std::optional<RunningMeanStd> return_stats;
};

// "<dir>/ckpt-<updates, 9 digits>.pt".
std::string CheckpointPath(const std::string& dir, int64_t updates);

// optimizer, generator and return_stats may be null.
absl::Status SaveCheckpoint(const std::string& path, const v1::RunConfig& config,
                            const TrainingCounters& counters, policy::ActorCritic& net,
                            torch::optim::Optimizer* optimizer, at::Generator* generator,
                            const RunningMeanStd* return_stats = nullptr);

// Rebuilds the network from the stored config and loads its weights. With a
// non-null `expected` network, every parameter must match its shape (a
// checkpoint of another architecture is rejected) and the weights are loaded
// into it; optimizer / generator state is restored when given.
absl::StatusOr<CheckpointContents> LoadCheckpoint(const std::string& path,
                                                  policy::ActorCritic* expected = nullptr,
                                                  torch::optim::Optimizer* optimizer = nullptr,
                                                  at::Generator* generator = nullptr);

// A new run's starting weights: policy.init_checkpoint (a checkpoint file)
// loaded into *net, which must be of the config's architecture; nothing when
// the field is empty. Returns the counters of the source checkpoint (for the
// log line). NOT_FOUND / INVALID_ARGUMENT naming the field and the path: a
// directory (the CLI resolves those), a file that is not a checkpoint, a
// network of another kind or shape.
absl::StatusOr<TrainingCounters> LoadInitialWeights(const v1::RunConfig& config,
                                                    policy::ActorCritic* net);

// Tries `load` on the checkpoints of dir, newest first, until one succeeds;
// returns its path. Those that failed go to *failed (path, error), newest
// first. DATA_LOSS naming dir and every error when none loads, NOT_FOUND
// when there is none.
struct FailedCheckpoint {
  std::string path;
  absl::Status error;
};
absl::StatusOr<std::string> LoadNewestUsable(
    const std::string& dir, const std::function<absl::Status(const std::string&)>& load,
    std::vector<FailedCheckpoint>* failed);

// Checkpoint files in dir, oldest first.
std::vector<std::string> ListCheckpoints(const std::string& dir);
// Removes all but the newest keep_last checkpoints.
absl::Status PruneCheckpoints(const std::string& dir, int keep_last);

}  // namespace crowdrl::learner

#endif  // CROWDRL_LEARNER_CHECKPOINT_H_
