// A learned policy's checkpoint as a command reads it: --checkpoint resolved
// (a file, or a directory's best or newest), loaded, and its stored config
// changed by --set and the command's own flags. One place for what eval,
// export, bench env and render do with a checkpoint.
#ifndef CROWDRL_CLI_CHECKPOINT_CONFIG_H_
#define CROWDRL_CLI_CHECKPOINT_CONFIG_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "cli/commands.h"
#include "experiments/results.h"
#include "learner/checkpoint.h"

namespace crowdrl::cli {

struct CommandCheckpoint {
  experiments::ResolvedCheckpoint resolved;
  // contents.config: the stored config with --set and `extra` applied.
  learner::CheckpointContents contents;
};

// INVALID_ARGUMENT also when that config's observation layout
// (env.predictor, env.predict_steps) is not the one the network reads.
absl::StatusOr<CommandCheckpoint> LoadCommandCheckpoint(const CommandContext& context,
                                                        const std::string& path,
                                                        const std::vector<std::string>& extra);

}  // namespace crowdrl::cli

#endif  // CROWDRL_CLI_CHECKPOINT_CONFIG_H_
