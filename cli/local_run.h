// crowdrl train's and bench train's local run: the learner in this process,
// its actors as child processes that are restarted when they die, and the
// progress lines both print.
#ifndef CROWDRL_CLI_LOCAL_RUN_H_
#define CROWDRL_CLI_LOCAL_RUN_H_

#include <functional>
#include <string>

#include "absl/status/statusor.h"
#include "crowdrl/v1/config.pb.h"
#include "learner/learner.h"

namespace crowdrl::cli {

// "12,480/96,000 env steps (13%) | 2,104 steps/s | update 26 (v26) | return
// -4.21, SR 0.03 over 100 episodes | 2 actors | ETA 40 s"
std::string ProgressLine(const learner::LearnerProgress& p);

// Prints "<prefix>: <progress line>" to standard error at most every
// `interval_s` (and for the first update).
std::function<void(const learner::LearnerProgress&)> ProgressPrinter(const std::string& prefix,
                                                                     double interval_s);

// "distributed.envs_per_actor=<ppo.num_envs / actors>", checked.
absl::StatusOr<std::string> SplitEnvs(const v1::RunConfig& config, int actors);

struct LocalRunOptions {
  std::string run_dir;
  int actors = 2;
  bool resume = false;
  // Progress lines: "<prefix>: ..." at most every progress_interval_s.
  std::string prefix = "crowdrl train";
  double progress_interval_s = 2.0;
  int torch_threads = 0;        // learner::LearnerOptions::torch_threads
  std::string metrics_address;  // the learner's; actors get the next ports
};

struct LocalRunResult {
  learner::LearnerProgress final;
  std::string last_checkpoint;
  int actor_restarts = 0;
  // Steady state: between the first and the last update.
  double steady_env_steps_per_s = 0.0;
};

// The options with --torch_threads and --metrics_address from the flags.
LocalRunOptions LocalRunFlags(const std::string& run_dir, int actors);

// Trains `config` (its envs_per_actor already split) to its budget: the
// learner on 127.0.0.1 and `actors` crowdrl actor processes, which get SIGHUP
// if this process dies; an actor that fails is replaced (up to 20 starts).
absl::StatusOr<LocalRunResult> RunLocal(const v1::RunConfig& config,
                                        const LocalRunOptions& options);

}  // namespace crowdrl::cli

#endif  // CROWDRL_CLI_LOCAL_RUN_H_
