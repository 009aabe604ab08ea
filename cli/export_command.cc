// crowdrl export: a checkpoint's weights under a config changed by --set.
// What shipping a model needs when its run named files by paths of the
// training machine (env.predictor_model, policy.init_checkpoint): the copy
// carries repository-relative ones, so `crowdrl eval --checkpoint=models/..`
// works on a fresh clone. The network must still be the one the new config
// builds (a --set that changes its shape is refused), and the new config
// passes the same validation as any other (a gst model that does not exist
// or predicts another horizon is refused).
#include <torch/torch.h>

#include <cstdio>
#include <string>

#include "absl/flags/flag.h"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "cli/checkpoint_config.h"
#include "cli/commands.h"
#include "cli/flags.h"
#include "common/status_macros.h"
#include "experiments/results.h"
#include "learner/checkpoint.h"
#include "policy/policy.h"

namespace crowdrl::cli {

absl::Status RunExport(const CommandContext& context) {
  const std::string given = absl::GetFlag(FLAGS_checkpoint);
  const std::string out = absl::GetFlag(FLAGS_out);
  if (given.empty() || out.empty()) {
    return absl::InvalidArgumentError(
        "export needs --checkpoint (a checkpoint file or run directory) and --out (the file "
        "to write)");
  }
  if (!absl::GetFlag(FLAGS_config).empty()) {
    return absl::InvalidArgumentError(
        "--checkpoint brings its own config; change it with --set, not --config");
  }
  CROWDRL_ASSIGN_OR_RETURN(const CommandCheckpoint source,
                           LoadCommandCheckpoint(context, given, {}));
  const experiments::ResolvedCheckpoint& resolved = source.resolved;
  const learner::CheckpointContents& loaded = source.contents;
  if (resolved.path == out) {
    return absl::InvalidArgumentError(
        absl::StrCat("--out ", out, " is the checkpoint itself; write a copy elsewhere"));
  }
  // The weights must fit the network the new config builds: loading the
  // checkpoint into it checks every parameter's name and shape.
  CROWDRL_ASSIGN_OR_RETURN(policy::ActorCritic net, policy::MakeNetwork(loaded.config));
  CROWDRL_RETURN_IF_ERROR(learner::LoadCheckpoint(resolved.path, &net).status());
  CROWDRL_RETURN_IF_ERROR(learner::SaveCheckpoint(
      out, loaded.config, loaded.counters, net, /*optimizer=*/nullptr, /*generator=*/nullptr,
      loaded.return_stats ? &*loaded.return_stats : nullptr));
  std::fprintf(stderr, "crowdrl export: %s (%s, update %lld) -> %s%s%s\n",
               resolved.path.c_str(), resolved.Describe().c_str(),
               static_cast<long long>(loaded.counters.updates), out.c_str(),
               context.overrides.empty() ? "" : " with --set ",
               absl::StrJoin(context.overrides, " --set ").c_str());
  return absl::OkStatus();
}

}  // namespace crowdrl::cli
