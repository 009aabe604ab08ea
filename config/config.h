// Run configuration: the embedded default, text-format files, `--set`
// overrides and validation. Every error names the field (or file:line:col),
// the rule and the value, e.g.
//   "reward.adaptive.sigma must be > 0, got -1".
// Order of precedence: embedded default < --config file < --set overrides.
#ifndef CROWDRL_CONFIG_CONFIG_H_
#define CROWDRL_CONFIG_CONFIG_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "crowdrl/v1/config.pb.h"

namespace crowdrl {

// configs/default.textproto, compiled into the binary.
absl::string_view DefaultConfigText();

// Parses text format and merges it onto *config; `source` names the input in
// errors ("configs/x.textproto:3:7: ..."). Unknown fields are rejected with
// the list of valid ones.
absl::Status MergeConfigText(absl::string_view text, absl::string_view source,
                             v1::RunConfig* config);
absl::Status MergeConfigFile(const std::string& path, v1::RunConfig* config);

// Applies "path.to.field=value" (scalar fields only).
absl::Status ApplyOverride(absl::string_view assignment, v1::RunConfig* config);

absl::Status ValidateRunConfig(const v1::RunConfig& config);

// Default, then the file (when `path` is not empty), then the overrides in
// order, then validation.
absl::StatusOr<v1::RunConfig> LoadRunConfig(
    const std::string& path, const std::vector<std::string>& overrides);

// Applies the overrides in order onto `base`, then validates.
absl::StatusOr<v1::RunConfig> OverrideRunConfig(
    v1::RunConfig base, const std::vector<std::string>& overrides);

// A config crowdrl wrote (a run's config.textproto, a grid's
// base_config.textproto) as it was written: parsed onto an empty message,
// not onto the default, and not validated (it describes a run that ran).
// Files written before ConfigToText printed every field leave out their
// falses and zeros, which the default would turn into its own values.
absl::StatusOr<v1::RunConfig> ReadWrittenConfig(const std::string& path);

// Fields added to the schema after crowdrl had written configs: where a
// written config (a checkpoint's, a run's config.textproto) predates one,
// it gets the value every run had before the field existed
// (ppo.matmul_precision: f32). ReadWrittenConfig and learner::LoadCheckpoint
// apply it; a config a person writes is merged onto the default instead.
void FillFieldsAddedLater(v1::RunConfig* config);

// The effective config as text format, every field (the falses and zeros
// too, optional fields when set), so that it reads back the same onto the
// default.
std::string ConfigToText(const v1::RunConfig& config);

// Seed of evaluation case 0: eval.first_seed, or the test cases' 1425.
uint32_t FirstEvalSeed(const v1::EvalConfig& config);
// Seed of validation case 0: checkpoint.validation_first_seed, or 425.
uint32_t FirstValidationSeed(const v1::CheckpointConfig& config);

}  // namespace crowdrl

#endif  // CROWDRL_CONFIG_CONFIG_H_
