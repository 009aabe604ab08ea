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

// The config a command runs with: the embedded default < --config file <
// --set < the command's own flags (`extra`, as --set assignments, applied
// last). With `stored` (the config a checkpoint carries) that is the base
// instead of the default and --config.
absl::StatusOr<v1::RunConfig> ResolveRunConfig(const CommandContext& context,
                                               const std::vector<std::string>& extra,
                                               const v1::RunConfig* stored = nullptr);

// The --humans flag as a list of human counts (empty when not given).
absl::StatusOr<std::vector<int>> HumanCounts();

absl::Status RunSimScenario(const CommandContext& context);
absl::Status RunSimRollout(const CommandContext& context);
absl::Status RunSimOrca(const CommandContext& context);
absl::Status RunEval(const CommandContext& context);
absl::Status RunExport(const CommandContext& context);
absl::Status RunBenchEnv(const CommandContext& context);
absl::Status RunBenchLearner(const CommandContext& context);
absl::Status RunConfigCommand(const CommandContext& context);
absl::Status RunTrain(const CommandContext& context);
absl::Status RunLearner(const CommandContext& context);
absl::Status RunActor(const CommandContext& context);
absl::Status RunBenchTrain(const CommandContext& context);
absl::Status RunBenchPredictor(const CommandContext& context);
absl::Status RunGrid(const CommandContext& context);
absl::Status RunReport(const CommandContext& context);
absl::Status RunRenderEpisode(const CommandContext& context);
absl::Status RunRenderRisk(const CommandContext& context);
absl::Status RunPredictorCollect(const CommandContext& context);
absl::Status RunPredictorTrain(const CommandContext& context);
absl::Status RunPredictorEval(const CommandContext& context);

}  // namespace crowdrl::cli

#endif  // CROWDRL_CLI_COMMANDS_H_
