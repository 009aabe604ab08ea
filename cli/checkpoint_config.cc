#include "cli/checkpoint_config.h"

#include "common/status_macros.h"
#include "policy/policy.h"

namespace crowdrl::cli {

absl::StatusOr<CommandCheckpoint> LoadCommandCheckpoint(const CommandContext& context,
                                                        const std::string& path,
                                                        const std::vector<std::string>& extra) {
  CommandCheckpoint c;
  CROWDRL_ASSIGN_OR_RETURN(c.resolved, experiments::ResolveCheckpoint(path));
  CROWDRL_ASSIGN_OR_RETURN(c.contents, learner::LoadCheckpoint(c.resolved.path));
  CROWDRL_ASSIGN_OR_RETURN(c.contents.config,
                           ResolveRunConfig(context, extra, &c.contents.config));
  CROWDRL_RETURN_IF_ERROR(policy::CheckSlotSize(c.contents.config.env(), c.contents.net));
  return c;
}

}  // namespace crowdrl::cli
