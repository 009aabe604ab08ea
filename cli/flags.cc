// Flag definitions shared by the subcommands, and config loading.
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/status/status.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "cli/commands.h"
#include "cli/flags.h"
#include "config/config.h"

ABSL_FLAG(std::string, config, "",
          "Text-format config file (proto/crowdrl/v1/config.proto); the "
          "embedded default fills what it leaves out.");
ABSL_FLAG(uint32_t, seed, 0,
          "Episode seed: the value passed to np.random.seed at reset "
          "(CrowdNav++ test case k is 1425 + k); predictor train: the training seed.");
ABSL_FLAG(std::vector<std::string>, humans, {},
          "Number of humans (env.human_num); eval and bench take a comma "
          "list, e.g. 10,20,30. Empty: from the config.");
ABSL_FLAG(std::string, robot_policy, "",
          "Scripted robot policy: zero | goal | orca. Empty: "
          "eval.robot_policy from the config.");
ABSL_FLAG(std::string, out, "",
          "Output file; empty writes to standard output (eval: the table "
          "always goes to standard output, --out adds JSON).");
ABSL_FLAG(std::string, input, "",
          "Input file: sim orca's CSV; predictor train's trajectory file (predictor collect).");
ABSL_FLAG(int32_t, cases, 0, "Test episodes (eval.cases); 0: from the config.");
ABSL_FLAG(int64_t, first_seed, -1,
          "Seed of evaluation case 0 (eval.first_seed): 1425 = the test cases, 425 = "
          "CrowdNav++'s validation cases (choose settings there); -1: from the config.");
ABSL_FLAG(std::string, protocol, "",
          "Test-seed protocol (eval.protocol): crowdrl (1425 + k, distinct "
          "cases) | crowdnav (CrowdNav++'s: cases 0, 2, 4, ... twice each).");
ABSL_FLAG(int32_t, threads, -1,
          "Worker threads (eval.threads); 0 = all cores, -1: from the config.");
ABSL_FLAG(std::string, predictor, "",
          "Human-slot predictor (env.predictor): none | const_vel | truth. "
          "Empty: from the config.");
ABSL_FLAG(double, seconds, 3.0, "Wall time per measurement (s).");
ABSL_FLAG(std::string, checkpoint, "",
          "Checkpoint of a learned policy: a ckpt-*.pt / best.pt file, or a run "
          "directory (or models/<row>), which means its checkpoints/best.pt, else its "
          "newest checkpoint. Its stored config is the base that --set and the other "
          "flags override.");
ABSL_FLAG(bool, profile, false,
          "bench learner: also profile one update per policy (ops by self time, "
          "scopes, FLOP/s beside a plain GEMM).");
ABSL_FLAG(bool, describe_policy, false,
          "Also print the network of policy.kind: sizes and parameter count.");
ABSL_FLAG(std::vector<std::string>, policies, std::vector<std::string>({"lite", "crowdnav"}),
          "Comma list of policy kinds to benchmark (lite, crowdnav, dsrnn).");

ABSL_FLAG(int32_t, actors, 2,
          "Actor processes to launch on this machine; ppo.num_envs is split "
          "evenly between them (distributed.envs_per_actor = num_envs / actors).");
ABSL_FLAG(std::string, run_dir, "",
          "Run directory (config, curves.csv, checkpoints/, logs/, results). "
          "train: empty = runs/train-<UTC time>.");
ABSL_FLAG(bool, resume, false,
          "Continue the run in --run_dir (predictor train: --out) from its newest checkpoint "
          "(counters, weights, optimizer); starts fresh when it has none.");
ABSL_FLAG(std::string, listen, "127.0.0.1:50051",
          "HOST:PORT the learner listens on (port 0 picks a free one); "
          "0.0.0.0:PORT accepts other machines.");
ABSL_FLAG(std::string, learner, "127.0.0.1:50051", "HOST:PORT of the learner.");
ABSL_FLAG(int32_t, envs, 0,
          "Envs this actor runs (K); 0 = the run's distributed.envs_per_actor. bench env: envs "
          "stepped as one batch (0 = 1).");
ABSL_FLAG(int64_t, parent_pid, 0,
          "actor: exit as on SIGTERM when process PARENT_PID, which must be this "
          "process's parent, exits (crowdrl train passes its own pid, so a killed train "
          "leaves no orphaned actors); 0: never.");
ABSL_FLAG(int32_t, torch_threads, 0,
          "LibTorch intra-op threads of the learner; 0 = LibTorch's default.");
ABSL_FLAG(bool, skip_eval, false, "Skip the evaluation of the final checkpoint.");
ABSL_FLAG(bool, eval_untrained, false,
          "Also evaluate the untrained policy (the run's initial weights, kept as "
          "<run_dir>/untrained.pt) and print its success rate beside the trained one's.");
ABSL_FLAG(std::vector<std::string>, modes, std::vector<std::string>({"sync", "async"}),
          "Comma list of distributed.mode values to benchmark.");
ABSL_FLAG(int64_t, steps, 0,
          "bench train: env-step budget per measurement (ppo.total_env_steps); 0 = 48000. "
          "predictor train: optimizer steps; 0 = 20000.");

ABSL_FLAG(std::string, tls_cert, "",
          "PEM certificate chain of this process: the learner's server "
          "certificate (turns TLS on), or an actor's client certificate for "
          "mutual TLS. Needs --tls_key.");
ABSL_FLAG(std::string, tls_key, "", "PEM private key of --tls_cert.");
ABSL_FLAG(std::string, tls_ca, "",
          "PEM CA certificate(s). learner: actors must present a certificate "
          "signed by it (mutual TLS). actor: the CA of the learner's "
          "certificate (turns TLS on).");
ABSL_FLAG(std::string, tls_server_name, "",
          "actor: the name to verify in the learner's certificate; empty = "
          "the host of --learner.");
ABSL_FLAG(std::string, auth_token_file, "",
          "File holding a shared token (one word). learner: every call must "
          "carry it; actor: sent with every call.");

ABSL_FLAG(std::string, metrics_address, "127.0.0.1:0",
          "HOST:PORT of this process's Prometheus /metrics endpoint; port 0 "
          "picks a free port (printed at start); empty turns metrics off. "
          "train: the learner's address; with a fixed port P the actors get "
          "P+1, P+2, ...");

ABSL_FLAG(int32_t, seeds, 1,
          "grid: seeds per parameter combination (the config's seed, seed+1, ...).");
ABSL_FLAG(int32_t, parallel, 1, "grid: cells trained at the same time.");
ABSL_FLAG(int32_t, cell, -1,
          "grid: run only this cell (0-based; e.g. a Kubernetes Indexed Job's "
          "JOB_COMPLETION_INDEX); -1 runs every unfinished cell.");
ABSL_FLAG(std::vector<std::string>, runs, {},
          "report: comma list of run directories (crowdrl train) and grid "
          "directories (crowdrl grid).");
ABSL_FLAG(std::string, reference, "",
          "report: a reference training curve CSV (env_steps, mean_return, entropy_per_dim, "
          "value_loss), e.g. ../shared/reference/crowdnav_training_curve_rand.csv, drawn "
          "beside the runs' curves.");
ABSL_FLAG(std::string, episodes_out, "",
          "eval: also write one CSV row per episode (humans, case, seed, outcome, steps, NT, PL, "
          "intrusion steps, return; experiments/results.h) to this file: what crowdrl report's "
          "paired comparisons over the same test cases read (as episodes.csv in a run "
          "directory).");
ABSL_FLAG(bool, check, false,
          "report: write nothing; exit 1 when --out (or a figure beside it) is not what the "
          "report of --runs would be (the committed tables are generated from the committed "
          "runs).");
ABSL_FLAG(std::string, format, "md", "report: md (Markdown + SVG files) | html (one file).");
ABSL_FLAG(int32_t, render_episodes, 1,
          "report: episodes to render per run (test cases 0, 1, ...); 0: none.");
ABSL_FLAG(bool, animate, true, "render episode: animated SVG (false: the whole path, static).");
ABSL_FLAG(int32_t, step, 0, "render risk: the episode step whose crowd is drawn.");
ABSL_FLAG(std::vector<std::string>, sigmas, std::vector<std::string>({"2", "6", "8", "10"}),
          "render risk: comma list of sigma values, one panel each.");

namespace crowdrl::cli {

absl::StatusOr<v1::RunConfig> ResolveRunConfig(const CommandContext& context,
                                               const std::vector<std::string>& extra,
                                               const v1::RunConfig* stored) {
  std::vector<std::string> overrides = context.overrides;
  overrides.insert(overrides.end(), extra.begin(), extra.end());
  if (stored != nullptr) return OverrideRunConfig(*stored, overrides);
  return LoadRunConfig(absl::GetFlag(FLAGS_config), overrides);
}

absl::StatusOr<std::vector<int>> HumanCounts() {
  std::vector<int> counts;
  for (const std::string& s : absl::GetFlag(FLAGS_humans)) {
    int n = 0;
    if (!absl::SimpleAtoi(s, &n) || n < 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--humans must be a comma list of counts >= 0, got \"", s, "\""));
    }
    counts.push_back(n);
  }
  return counts;
}

}  // namespace crowdrl::cli
ABSL_FLAG(int32_t, episodes, 500,
          "predictor collect / eval: episodes to record (seeds --first_seed + k).");
ABSL_FLAG(std::string, model, "", "predictor eval: a predictor model file (predictor train's gst.pt).");
ABSL_FLAG(int32_t, history, 8, "predictor train: observed frames per human the model reads (T).");
