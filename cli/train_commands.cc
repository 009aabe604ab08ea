// crowdrl train / learner / actor: the distributed actor-learner, run as one
// command on this machine (cli/local_run.h) or as separate parts.
#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/status/status.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "actor/actor.h"
#include "cli/commands.h"
#include "cli/flags.h"
#include "cli/local_run.h"
#include "cli/process.h"
#include "common/files.h"
#include "common/security.h"
#include "common/signals.h"
#include "common/status_macros.h"
#include "common/stopwatch.h"
#include "common/utc_time.h"
#include "config/config.h"
#include "config/enum_spelling.h"
#include "env/seeds.h"
#include "experiments/results.h"
#include "google/protobuf/util/message_differencer.h"
#include "learner/checkpoint.h"
#include "learner/learner.h"
#include "policy/matmul.h"
#include "policy/policy.h"

namespace crowdrl::cli {
namespace {

using Clock = SteadyClock;

// policy.init_checkpoint naming a directory (a run, a grid cell, a shipped
// model) becomes the checkpoint file it stands for, as `crowdrl eval` picks
// it, so the run's config records exactly which weights it started from.
absl::Status ResolveInitCheckpoint(v1::RunConfig* config) {
  const std::string given = config->policy().init_checkpoint();
  if (given.empty()) return absl::OkStatus();
  absl::StatusOr<experiments::ResolvedCheckpoint> resolved =
      experiments::ResolveCheckpoint(given);
  if (!resolved.ok()) {
    return absl::Status(resolved.status().code(),
                        absl::StrCat("policy.init_checkpoint: ", resolved.status().message()));
  }
  if (resolved->which != "file") {
    std::fprintf(stderr, "crowdrl: policy.init_checkpoint %s: %s (%s)\n", given.c_str(),
                 resolved->path.c_str(), resolved->Describe().c_str());
  }
  config->mutable_policy()->set_init_checkpoint(resolved->path);
  return absl::OkStatus();
}

// The run config: on --resume with a checkpoint in run_dir, the checkpoint's
// config with --set on top (a --config must describe that same config); else
// default < --config < --set < extra, with policy.init_checkpoint resolved.
absl::StatusOr<v1::RunConfig> RunConfigFor(const CommandContext& context,
                                           const std::string& run_dir,
                                           const std::vector<std::string>& extra) {
  if (absl::GetFlag(FLAGS_resume)) {
    const std::optional<std::string> newest = learner::LatestCheckpoint(run_dir);
    if (newest.has_value()) {
      // The config of the newest checkpoint that reads back (the learner sets
      // unreadable ones aside and resumes from the same one).
      learner::CheckpointContents stored;
      std::vector<learner::FailedCheckpoint> failed;
      CROWDRL_ASSIGN_OR_RETURN(
          const std::string latest_path,
          learner::LoadNewestUsable(
              run_dir + "/checkpoints",
              [&stored](const std::string& path) -> absl::Status {
                CROWDRL_ASSIGN_OR_RETURN(stored, learner::LoadCheckpoint(path));
                return absl::OkStatus();
              },
              &failed));
      const std::string* latest = &latest_path;
      CROWDRL_ASSIGN_OR_RETURN(v1::RunConfig resumed,
                               ResolveRunConfig(context, extra, &stored.config));
      // policy.init_checkpoint took effect when the run started: the same
      // --set again at resume (a grid or a pod repeating its command) keeps
      // the file the run recorded.
      const std::string& init = stored.config.policy().init_checkpoint();
      resumed.mutable_policy()->set_init_checkpoint(init);
      if (!absl::GetFlag(FLAGS_config).empty()) {
        // A restarted container passes the same --config again: accepted when
        // it describes the run being resumed (the actor split aside).
        CROWDRL_ASSIGN_OR_RETURN(v1::RunConfig given, ResolveRunConfig(context, extra));
        v1::RunConfig a = resumed;
        a.mutable_distributed()->clear_envs_per_actor();
        given.mutable_distributed()->clear_envs_per_actor();
        given.mutable_policy()->set_init_checkpoint(init);
        std::string diff;
        google::protobuf::util::MessageDifferencer differ;
        differ.ReportDifferencesToString(&diff);
        if (!differ.Compare(given, a)) {
          return absl::InvalidArgumentError(absl::StrCat(
              "--resume continues with the checkpoint's config (", *latest,
              "), and --config differs from it; change the run with --set, or drop --config. "
              "Differences (--config first):\n",
              diff));
        }
      }
      return resumed;
    }
  }
  CROWDRL_ASSIGN_OR_RETURN(v1::RunConfig config, ResolveRunConfig(context, extra));
  CROWDRL_RETURN_IF_ERROR(ResolveInitCheckpoint(&config));
  return config;
}

std::string DefaultRunDir() { return UtcNow("runs/train-%Y%m%d-%H%M%S"); }

// Runs `crowdrl eval` on the checkpoint in a child process (its table goes to
// our standard output).
absl::Status EvaluateCheckpoint(const std::string& checkpoint, const std::string& out) {
  std::vector<std::string> args = {SelfExe(), "eval", "--checkpoint=" + checkpoint,
                                    "--out=" + out};
  if (absl::GetFlag(FLAGS_cases) > 0) {
    args.push_back(absl::StrCat("--cases=", absl::GetFlag(FLAGS_cases)));
  }
  std::fflush(stdout);
  const absl::Status status = RunChild(args, ChildOptions{});
  if (!status.ok()) {
    return absl::InternalError(absl::StrCat("evaluating ", checkpoint, " failed: ",
                                            std::string(status.message())));
  }
  return absl::OkStatus();
}

// "success rate on 500 test cases at 5 humans: 0.000 untrained -> 0.61 trained"
// ("initial" instead of "untrained" for a run from policy.init_checkpoint).
absl::Status PrintBeforeAfter(const std::string& run_dir, const v1::RunConfig& config) {
  const v1::EvalConfig& eval = config.eval();
  CROWDRL_ASSIGN_OR_RETURN(const experiments::EvalFile before,
                           experiments::ReadEvalFile(run_dir + "/eval_untrained.json"));
  CROWDRL_ASSIGN_OR_RETURN(const experiments::EvalFile after,
                           experiments::ReadEvalFile(run_dir + "/eval.json"));
  if (before.rows.empty() || after.rows.empty()) return absl::OkStatus();
  const uint32_t first = FirstEvalSeed(eval);
  const std::string cases =
      first == env::kTestSeedBase
          ? absl::StrCat(after.cases, " test cases")
          : absl::StrCat(after.cases, " cases from seed ", first);
  std::printf("\nsuccess rate on %s at %d humans: %.3f %s -> %.3f trained\n", cases.c_str(),
              after.rows[0].humans, before.rows[0].m[experiments::kSr],
              config.policy().init_checkpoint().empty() ? "untrained" : "initial",
              after.rows[0].m[experiments::kSr]);
  return absl::OkStatus();
}

}  // namespace

absl::Status RunTrain(const CommandContext& context) {
  InstallStopSignalHandlers();
  std::string run_dir = absl::GetFlag(FLAGS_run_dir);
  if (run_dir.empty()) {
    if (absl::GetFlag(FLAGS_resume)) {
      return absl::InvalidArgumentError("--resume needs the --run_dir to continue");
    }
    run_dir = DefaultRunDir();
  }
  const int actors = absl::GetFlag(FLAGS_actors);
  CROWDRL_ASSIGN_OR_RETURN(v1::RunConfig config, RunConfigFor(context, run_dir, {}));
  CROWDRL_ASSIGN_OR_RETURN(const std::string split, SplitEnvs(config, actors));
  CROWDRL_ASSIGN_OR_RETURN(config, OverrideRunConfig(config, {split}));
  const bool eval_untrained =
      absl::GetFlag(FLAGS_eval_untrained) && !absl::GetFlag(FLAGS_skip_eval);
  const std::string untrained = run_dir + "/untrained.pt";
  if (eval_untrained && !std::filesystem::exists(untrained)) {
    // The learner's initial weights (the same seeded initialisation, or
    // policy.init_checkpoint's).
    CROWDRL_RETURN_IF_ERROR(MakeDirectories(run_dir));
    CROWDRL_ASSIGN_OR_RETURN(policy::ActorCritic initial, policy::MakeNetwork(config));
    CROWDRL_RETURN_IF_ERROR(learner::LoadInitialWeights(config, &initial).status());
    CROWDRL_RETURN_IF_ERROR(learner::SaveCheckpoint(untrained, config, {}, initial, nullptr,
                                                    nullptr));
  }
  const Clock::time_point start = Clock::now();
  LocalRunOptions local = LocalRunFlags(run_dir, actors);
  local.resume = absl::GetFlag(FLAGS_resume);
  CROWDRL_ASSIGN_OR_RETURN(const LocalRunResult result, RunLocal(config, local));
  const double train_s = SecondsSince(start);
  if (StopRequested()) {
    std::fprintf(stderr, "crowdrl train: stopped; continue with --resume --run_dir=%s\n",
                 run_dir.c_str());
    return absl::OkStatus();
  }
  if (!absl::GetFlag(FLAGS_skip_eval) && !result.last_checkpoint.empty()) {
    if (eval_untrained) {
      std::fprintf(stderr, "crowdrl train: evaluating the %s policy on the test cases\n",
                   config.policy().init_checkpoint().empty() ? "untrained" : "initial");
      CROWDRL_RETURN_IF_ERROR(EvaluateCheckpoint(untrained, run_dir + "/eval_untrained.json"));
    }
    // The run directory: its best checkpoint when the learner kept one.
    std::fprintf(stderr, "crowdrl train: evaluating %s on the test cases\n", run_dir.c_str());
    CROWDRL_RETURN_IF_ERROR(EvaluateCheckpoint(run_dir, run_dir + "/eval.json"));
    if (eval_untrained) {
      CROWDRL_RETURN_IF_ERROR(PrintBeforeAfter(run_dir, config));
    }
  }
  std::fprintf(stderr,
               "crowdrl train: done in %s (training %s, %d actor restarts). Run directory %s: "
               "config.textproto, curves.csv, checkpoints/, logs/, summary.json%s\n",
               Duration(SecondsSince(start)).c_str(), Duration(train_s).c_str(),
               result.actor_restarts, run_dir.c_str(),
               absl::GetFlag(FLAGS_skip_eval) ? "" : ", eval.json");
  return absl::OkStatus();
}

namespace {

// The credential flags shared by the learner and the actor.
SecurityFiles SecurityFlags() {
  SecurityFiles files;
  files.cert = absl::GetFlag(FLAGS_tls_cert);
  files.key = absl::GetFlag(FLAGS_tls_key);
  files.ca = absl::GetFlag(FLAGS_tls_ca);
  files.token = absl::GetFlag(FLAGS_auth_token_file);
  return files;
}

}  // namespace

absl::Status RunLearner(const CommandContext& context) {
  InstallStopSignalHandlers();
  const std::string run_dir = absl::GetFlag(FLAGS_run_dir);
  if (run_dir.empty()) return absl::InvalidArgumentError("--run_dir is required");
  CROWDRL_ASSIGN_OR_RETURN(const v1::RunConfig config, RunConfigFor(context, run_dir, {}));
  learner::LearnerOptions options;
  options.run_dir = run_dir;
  options.listen = absl::GetFlag(FLAGS_listen);
  options.resume = absl::GetFlag(FLAGS_resume);
  options.torch_threads = absl::GetFlag(FLAGS_torch_threads);
  options.on_update = ProgressPrinter("crowdrl learner", 5.0);
  options.metrics_address = absl::GetFlag(FLAGS_metrics_address);
  CROWDRL_ASSIGN_OR_RETURN(ServerSecurity security, LoadServerSecurity(SecurityFlags()));
  const std::string host = options.listen.substr(0, options.listen.rfind(':'));
  const bool loopback = absl::StartsWith(host, "127.") || host == "localhost" || host == "[::1]";
  if (!security.tls && !security.token.empty()) {
    std::fprintf(stderr,
                 "crowdrl learner: warning: the shared token travels in clear text without TLS "
                 "(--tls_cert / --tls_key)\n");
  } else if (!security.tls && security.token.empty() && !loopback) {
    std::fprintf(stderr,
                 "crowdrl learner: warning: listening on %s in plaintext with no token: anyone "
                 "who reaches this port can join the run (docs/reliability.md, \"Who may "
                 "connect\")\n",
                 options.listen.c_str());
  }
  const std::string security_description = security.Describe();
  options.security = std::make_shared<const ServerSecurity>(std::move(security));
  CROWDRL_ASSIGN_OR_RETURN(std::unique_ptr<learner::Learner> learner,
                           learner::Learner::Create(config, options));
  const std::string address = absl::StrCat(host, ":", learner->port());
  if (!options.metrics_address.empty()) {
    CROWDRL_RETURN_IF_ERROR(WriteFileAtomically(run_dir + "/metrics.address",
                                                learner->metrics_address() + "\n"));
    std::fprintf(stderr, "crowdrl learner: metrics on http://%s/metrics\n",
                 learner->metrics_address().c_str());
  }
  std::fprintf(stderr,
               "crowdrl learner: listening on %s (%s; %s mode, %d envs x %d steps per update, "
               "budget %s env steps)\n",
               address.c_str(), security_description.c_str(),
               EnumSpelling(config.distributed().mode()).c_str(), config.ppo().num_envs(),
               config.ppo().num_steps(), Thousands(config.ppo().total_env_steps()).c_str());
  std::fprintf(stderr, "crowdrl learner: matrix products: %s; ppo.matmul_precision %s\n",
               policy::MatmulDescription().c_str(),
               EnumSpelling(config.ppo().matmul_precision()).c_str());
  // Last: whoever finds the address file also finds the lines above.
  CROWDRL_RETURN_IF_ERROR(WriteFileAtomically(run_dir + "/learner.address", address + "\n"));
  CROWDRL_RETURN_IF_ERROR(learner->Run());
  std::fprintf(stderr, "crowdrl learner: %s\n", ProgressLine(learner->progress()).c_str());
  return absl::OkStatus();
}

absl::Status RunActor(const CommandContext& context) {
  if (!context.overrides.empty()) {
    return absl::InvalidArgumentError(
        "an actor takes its config from the learner; pass --config / --set to the learner");
  }
  actor::ActorOptions options;
  options.learner_address = absl::GetFlag(FLAGS_learner);
  options.num_envs = absl::GetFlag(FLAGS_envs);
  options.summary_path = absl::GetFlag(FLAGS_out);
  options.metrics_address = absl::GetFlag(FLAGS_metrics_address);
  options.security = SecurityFlags();
  options.security.server_name = absl::GetFlag(FLAGS_tls_server_name);
  if (options.num_envs < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("--envs must be >= 0, got ", options.num_envs));
  }
  if (const int64_t parent = absl::GetFlag(FLAGS_parent_pid); parent != 0) {
    // SIGTERM when the parent dies: the actor's usual clean stop.
    if (prctl(PR_SET_PDEATHSIG, SIGTERM) != 0) {
      return absl::InternalError(absl::StrCat("prctl(PR_SET_PDEATHSIG): ", std::strerror(errno)));
    }
    if (getppid() != parent) {
      return absl::FailedPreconditionError(absl::StrCat(
          "--parent_pid=", parent, " is not this actor's parent (", getppid(),
          "): it has exited, or the flag is wrong"));
    }
  }
  actor::Actor actor(options);
  return actor.Run();
}

}  // namespace crowdrl::cli
