// Subcommands of the crowdrl binary. Each returns a Status; main() prints
// the message and exits non-zero (2 for bad input).
#ifndef CROWDRL_CLI_COMMANDS_H_
#define CROWDRL_CLI_COMMANDS_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "crowdrl/v1/config.pb.h"

namespace crowdrl::cli {

struct CommandContext {
  std::vector<std::string> overrides;  // the --set assignments, in order
  std::vector<std::string> params;     // the --param flags (grid), in order
};

// The effective config: default < --config file < --set < command flags
// (`extra` holds the flags' own assignments, applied last).
absl::StatusOr<v1::RunConfig> LoadConfig(const CommandContext& context,
                                         const std::vector<std::string>& extra);

// The --humans flag as a list of human counts (empty when not given).
absl::StatusOr<std::vector<int>> HumanCounts();

absl::Status RunSimScenario(const CommandContext& context);
absl::Status RunSimRollout(const CommandContext& context);
absl::Status RunSimOrca(const CommandContext& context);
absl::Status RunEval(const CommandContext& context);
absl::Status RunBenchEnv(const CommandContext& context);
absl::Status RunBenchLearner(const CommandContext& context);
absl::Status RunConfigCommand(const CommandContext& context);
absl::Status RunTrain(const CommandContext& context);
absl::Status RunLearner(const CommandContext& context);
absl::Status RunActor(const CommandContext& context);
absl::Status RunBenchTrain(const CommandContext& context);
absl::Status RunGrid(const CommandContext& context);
absl::Status RunReport(const CommandContext& context);
absl::Status RunRenderEpisode(const CommandContext& context);
absl::Status RunRenderRisk(const CommandContext& context);

}  // namespace crowdrl::cli

#endif  // CROWDRL_CLI_COMMANDS_H_
