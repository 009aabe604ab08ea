// The single `crowdrl` binary: subcommands wire env/ and common/ together.
//   crowdrl train | learner | actor | sim scenario | sim rollout | sim orca |
//           eval | export | bench ... | grid | report | render ... |
//           predictor ... | config
// `crowdrl <command> --help` lists that command's flags; `--set
// path.to.field=value` (repeatable) overrides any config field.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/flags/reflection.h"
#include "absl/flags/usage.h"
#include "absl/status/status.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/strip.h"
#include "cli/commands.h"
#include "cli/version.h"
#include "policy/allocator.h"
#include "policy/matmul.h"
#include "predictor/gst_predictor.h"

namespace crowdrl::cli {
namespace {

struct Command {
  std::vector<std::string> words;  // e.g. {"sim", "scenario"}
  const char* summary;
  std::vector<std::string> flags;  // flag names it reads
  absl::Status (*run)(const CommandContext&);
};

const std::vector<Command>& Commands() {
  static const auto* commands = new std::vector<Command>{
      {{"train"},
       "Train on this machine: one learner and --actors actor processes on "
       "loopback, then evaluate the final checkpoint.",
       {"actors", "run_dir", "resume", "metrics_address", "torch_threads", "skip_eval",
        "eval_untrained", "cases", "config"},
       RunTrain},
      {{"learner"},
       "Run the learner alone (gRPC server, PPO, checkpoints) for actors on "
       "other machines.",
       {"listen", "run_dir", "resume", "metrics_address", "torch_threads", "config", "tls_cert",
        "tls_key", "tls_ca", "auth_token_file"},
       RunLearner},
      {{"actor"},
       "Run one actor: register with the learner, step K envs, stream chunks; "
       "reconnects by itself.",
       {"learner", "envs", "metrics_address", "out", "parent_pid", "tls_cert", "tls_key", "tls_ca",
        "tls_server_name", "auth_token_file"},
       RunActor},
      {{"sim", "scenario"},
       "Print the initial state of one episode as JSON.",
       {"seed", "humans", "out", "config"},
       RunSimScenario},
      {{"sim", "rollout"},
       "Run one episode with a scripted robot; one JSON object per step.",
       {"seed", "humans", "robot_policy", "out", "config"},
       RunSimRollout},
      {{"sim", "orca"},
       "Ego-only ORCA velocities for the agents of a CSV file "
       "(case,neighbor_dist,px,py,vx,vy,radius,v_pref,gx,gy).",
       {"input", "out", "config"},
       RunSimOrca},
      {{"eval"},
       "Evaluate a scripted robot policy or a learned checkpoint on the test "
       "cases; prints the metrics table (SR, collision, timeout, NT, PL, ITR, "
       "SD).",
       {"robot_policy", "checkpoint", "cases", "first_seed", "humans", "protocol", "threads", "out",
        "episodes_out", "config"},
       RunEval},
      {{"export"},
       "Copy a checkpoint (file or run directory: its best) with its stored "
       "config changed by --set, e.g. a repository-relative "
       "env.predictor_model for a shipped model; the network must still fit.",
       {"checkpoint", "out"},
       RunExport},
      {{"bench", "env"},
       "Env steps per second on one thread (goal-seeking robot, auto-reset), "
       "--envs envs stepped as one batch; --checkpoint drives it with that policy "
       "through the actor's rollout loop (an actor process's rate).",
       {"humans", "predictor", "envs", "seconds", "checkpoint", "config"},
       RunBenchEnv},
      {{"bench", "learner"},
       "PPO update time and samples/s, and batched inference actions/s, per "
       "policy kind.",
       {"policies", "seconds", "profile", "config"},
       RunBenchLearner},
      {{"bench", "predictor"},
       "GST predictor inference time per batched call (1, 8, 16 envs) on "
       "recorded windows; --profile adds the op table.",
       {"model", "humans", "seconds", "profile", "config"},
       RunBenchPredictor},
      {{"bench", "train"},
       "End-to-end env steps/s of a local run (learner + --actors actors) per "
       "distributed mode.",
       {"actors", "modes", "steps", "torch_threads", "out", "config"},
       RunBenchTrain},
      {{"grid"},
       "Train and evaluate every cell of a parameter grid (--param x --seeds), "
       "each in its own run directory; resumable; aggregate tables and heatmaps.",
       {"out", "seeds", "parallel", "cell", "actors", "cases", "first_seed", "humans",
        "torch_threads", "config"},
       RunGrid},
      {{"report"},
       "A Markdown or HTML report of run and grid directories: Table 1/2/3-shaped "
       "tables beside the paper's numbers, adaptive-vs-fixed differences with 95 % intervals, "
       "training curves, rendered episodes; into a page's <!-- crowdrl report: begin/end --> "
       "section when --out has one; --check compares instead of writing.",
       {"runs", "out", "format", "render_episodes", "reference", "check"},
       RunReport},
      {{"render", "episode"},
       "Draw one episode (robot, humans in and out of sensor range, predicted "
       "positions) as SVG, animated by default.",
       {"checkpoint", "robot_policy", "seed", "humans", "animate", "out", "config"},
       RunRenderEpisode},
      {{"render", "risk"},
       "Draw the risk field C(sigma) over the plane for one crowd state, one "
       "panel per --sigmas value, as SVG.",
       {"seed", "humans", "step", "sigmas", "out", "config"},
       RunRenderRisk},
      {{"predictor", "collect"},
       "Record seeded crowd trajectories (positions, visibility, tracks) as a "
       "scripted robot sees them, for predictor train.",
       {"out", "episodes", "first_seed", "humans", "robot_policy", "config"},
       RunPredictorCollect},
      {{"predictor", "train"},
       "Train the GST trajectory predictor on a collected file; progress, "
       "checkpoints, resumable; writes OUT/gst.pt.",
       {"input", "out", "steps", "history", "seed", "resume"},
       RunPredictorTrain},
      {{"predictor", "eval"},
       "ADE and FDE of a predictor model on held-out seeds, beside const_vel "
       "and truth; a table, --out adds JSON.",
       {"model", "episodes", "first_seed", "humans", "robot_policy", "out", "config"},
       RunPredictorEval},
      {{"config"},
       "Print the effective config (default < --config < --set) as text "
       "format; --describe_policy prints the network instead.",
       {"describe_policy", "out", "config"},
       RunConfigCommand},
  };
  return *commands;
}

std::string CommandName(const Command& c) { return absl::StrJoin(c.words, " "); }

void PrintOverview() {
  std::printf(
      "crowdrl: crowd-navigation RL with CrowdNav++-faithful simulation.\n\n"
      "Usage: crowdrl <command> [flags]\n\nCommands:\n");
  size_t width = 0;
  for (const Command& c : Commands()) width = std::max(width, CommandName(c).size());
  for (const Command& c : Commands()) {
    std::printf("  %-*s  %s\n", static_cast<int>(width), CommandName(c).c_str(), c.summary);
  }
  std::printf(
      "\nEvery command takes --config=FILE and --set path.to.field=value "
      "(repeatable).\n`crowdrl <command> --help` lists its flags; "
      "docs/cli.md has the details; `crowdrl --version` the build.\n");
}

void PrintCommandHelp(const Command& c) {
  std::printf("crowdrl %s: %s\n\nFlags:\n", CommandName(c).c_str(), c.summary);
  for (const std::string& name : c.flags) {
    const absl::CommandLineFlag* flag = absl::FindCommandLineFlag(name);
    if (flag == nullptr) continue;
    std::printf("  --%s (default: \"%s\")\n      %s\n", name.c_str(),
                flag->DefaultValue().c_str(), flag->Help().c_str());
  }
  if (c.run == RunGrid) {
    std::printf(
        "  --param path.to.field=v1,v2,... (repeatable)\n      One axis of the grid; "
        "the cells are the cartesian product of all --param values x --seeds.\n");
  }
  std::printf(
      "  --set path.to.field=value (repeatable)\n      Override one config "
      "field, e.g. --set env.human_num=30 --set reward.kind=adaptive.\n");
}

int Main(int argc, char** argv) {
  absl::SetProgramUsageMessage(
      "crowdrl <command> [flags]; run `crowdrl --help` for the commands.");
  // Split off what abseil cannot parse itself: the repeatable --set and
  // --param (each value may contain commas) and the per-command --help.
  std::vector<char*> rest = {argv[0]};
  std::vector<std::string> overrides;
  std::vector<std::string> params;
  std::vector<std::string> words;
  bool help = false;
  struct Repeatable {
    const char* name;  // without dashes
    const char* value_hint;
    std::vector<std::string>* values;
  };
  const Repeatable repeatable[] = {{"set", "path.to.field=value", &overrides},
                                   {"param", "path.to.field=v1,v2,...", &params}};
  for (int i = 1; i < argc; ++i) {
    const char* arg = argv[i];
    const Repeatable* matched = nullptr;
    const char* inline_value = nullptr;
    for (const Repeatable& r : repeatable) {
      const std::string one = absl::StrCat("-", r.name), two = absl::StrCat("--", r.name);
      if (arg == one || arg == two) matched = &r;
      if (absl::StartsWith(arg, two + "=")) matched = &r, inline_value = arg + two.size() + 1;
    }
    if (matched != nullptr) {
      if (inline_value == nullptr && i + 1 >= argc) {
        std::fprintf(stderr, "crowdrl: --%s needs %s\n", matched->name, matched->value_hint);
        return 2;
      }
      matched->values->emplace_back(inline_value != nullptr ? inline_value : argv[++i]);
    } else if (std::strcmp(arg, "--version") == 0) {
      std::fputs(VersionText().c_str(), stdout);
      return 0;
    } else if (std::strcmp(arg, "--help") == 0 || std::strcmp(arg, "-h") == 0 ||
               std::strcmp(arg, "-help") == 0) {
      help = true;
    } else {
      if (arg[0] != '-' && words.size() < 2 && rest.size() == words.size() + 1) {
        words.emplace_back(arg);
      }
      rest.push_back(argv[i]);
    }
  }

  const Command* command = nullptr;
  for (const Command& c : Commands()) {
    if (words.size() >= c.words.size() &&
        std::equal(c.words.begin(), c.words.end(), words.begin())) {
      command = &c;
      break;
    }
  }
  if (command == nullptr && words.empty() &&
      std::any_of(rest.begin() + 1, rest.end(),
                  [](const char* a) { return std::strcmp(a, "--helpfull") == 0; })) {
    // Every flag of the binary, by abseil (it prints and exits).
    int rest_argc = static_cast<int>(rest.size());
    absl::ParseCommandLine(rest_argc, rest.data());
  }
  if (command == nullptr) {
    if (help || words.empty()) {
      PrintOverview();
      return help ? 0 : 2;
    }
    std::fprintf(stderr, "crowdrl: unknown command \"%s\"; run crowdrl --help\n",
                 absl::StrJoin(words, " ").c_str());
    return 2;
  }
  if (help) {
    PrintCommandHelp(*command);
    return 0;
  }

  int rest_argc = static_cast<int>(rest.size());
  std::vector<char*> positional = absl::ParseCommandLine(rest_argc, rest.data());
  if (positional.size() != command->words.size() + 1) {
    std::fprintf(stderr, "crowdrl %s: unexpected argument \"%s\"\n",
                 CommandName(*command).c_str(),
                 positional[command->words.size() + 1]);
    return 2;
  }
  // A flag of another command is a mistake, not something to ignore
  // (`crowdrl actor --run_dir=x` would otherwise run without it).
  for (size_t i = 1; i < rest.size(); ++i) {
    absl::string_view arg = rest[i];
    if (arg == "--") break;
    if (!absl::ConsumePrefix(&arg, "--") && !absl::ConsumePrefix(&arg, "-")) continue;
    std::string name(arg.substr(0, arg.find('=')));
    const absl::CommandLineFlag* flag = absl::FindCommandLineFlag(name);
    if (flag == nullptr && absl::StartsWith(name, "no")) {  // --noresume
      name = name.substr(2);
      flag = absl::FindCommandLineFlag(name);
    }
    if (flag == nullptr || !absl::StrContains(flag->Filename(), "cli/flags.cc")) {
      continue;  // a value, or one of abseil's own (--flagfile, --undefok, ...)
    }
    if (std::find(command->flags.begin(), command->flags.end(), name) == command->flags.end()) {
      std::fprintf(stderr,
                   "crowdrl %s: --%s is not a flag of this command; `crowdrl %s --help` lists "
                   "its flags\n",
                   CommandName(*command).c_str(), name.c_str(),
                   CommandName(*command).c_str());
      return 2;
    }
  }
  CommandContext context;
  context.overrides = overrides;
  context.params = params;
  if (!params.empty() && command->run != RunGrid) {
    std::fprintf(stderr, "crowdrl %s: --param is a flag of crowdrl grid only\n",
                 CommandName(*command).c_str());
    return 2;
  }
  // The matrix products' backend (policy/matmul.h) is read at the first
  // product; a misspelt CROWDRL_MATMUL is an error here, not a warning later.
  absl::Status status = policy::MatmulBackendFromEnvironment().status();
  if (status.ok()) status = command->run(context);
  if (!status.ok()) {
    std::fprintf(stderr, "crowdrl %s: error: %s\n", CommandName(*command).c_str(),
                 std::string(status.message()).c_str());
    return status.code() == absl::StatusCode::kInvalidArgument ||
                   status.code() == absl::StatusCode::kNotFound
               ? 2
               : 1;
  }
  return 0;
}

}  // namespace
}  // namespace crowdrl::cli

int main(int argc, char** argv) {
  crowdrl::policy::TuneAllocatorForTorch();
  crowdrl::predictor::RegisterGstPredictorLoader();
  return crowdrl::cli::Main(argc, argv);
}
