// crowdrl report / render episode / render risk: pictures and reports of
// runs. The drawing is in experiments/; this file loads configs and learned
// policies for it.
#include <torch/torch.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/status/status.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "cli/checkpoint_config.h"
#include "cli/commands.h"
#include "cli/flags.h"
#include "cli/output.h"
#include "common/status_macros.h"
#include "config/enum_spelling.h"
#include "config/env_params.h"
#include "env/crowd_env.h"
#include "env/robot_policy.h"
#include "env/seeds.h"
#include "experiments/render.h"
#include "experiments/report.h"
#include "experiments/results.h"
#include "learner/checkpoint.h"
#include "policy/learned_robot_policy.h"

namespace crowdrl::cli {
namespace {

// The config and robot policy of --checkpoint (its stored config) or of
// --robot_policy (default orca) with --config.
struct Scene {
  v1::RunConfig config;
  std::unique_ptr<env::RobotPolicy> policy;
  std::string label;
};

// The checkpoint's stored config with --set (of `context`) and `extra`.
absl::StatusOr<Scene> SceneFromCheckpoint(const std::string& checkpoint_or_dir,
                                          const CommandContext& context,
                                          const std::vector<std::string>& extra) {
  CROWDRL_ASSIGN_OR_RETURN(const CommandCheckpoint loaded,
                           LoadCommandCheckpoint(context, checkpoint_or_dir, extra));
  const std::string& checkpoint = loaded.resolved.path;
  Scene scene;
  scene.config = loaded.contents.config;
  torch::set_num_threads(1);
  scene.policy = std::make_unique<policy::LearnedRobotPolicy>(loaded.contents.net);
  // "<run directory>/<checkpoint file>": enough to tell runs apart.
  const std::filesystem::path path(checkpoint);
  scene.label = (path.parent_path().parent_path().filename() / path.filename()).string();
  return scene;
}

absl::StatusOr<Scene> LoadScene(const CommandContext& context) {
  std::vector<std::string> extra;
  const std::vector<std::string> humans = absl::GetFlag(FLAGS_humans);
  if (humans.size() > 1) return absl::InvalidArgumentError("--humans takes one count here");
  if (humans.size() == 1) extra.push_back("env.human_num=" + humans[0]);
  const std::string checkpoint = absl::GetFlag(FLAGS_checkpoint);
  if (!checkpoint.empty()) {
    if (!absl::GetFlag(FLAGS_robot_policy).empty() || !absl::GetFlag(FLAGS_config).empty()) {
      return absl::InvalidArgumentError(
          "--checkpoint brings its own policy and config; change it with --set");
    }
    return SceneFromCheckpoint(checkpoint, context, extra);
  }
  Scene scene;
  CROWDRL_ASSIGN_OR_RETURN(scene.config, ResolveRunConfig(context, extra));
  const std::string name = absl::GetFlag(FLAGS_robot_policy).empty()
                               ? std::string("orca")
                               : absl::GetFlag(FLAGS_robot_policy);
  CROWDRL_ASSIGN_OR_RETURN(scene.policy, env::MakeRobotPolicy(name));
  scene.label = absl::StrCat(name, " robot");
  return scene;
}

uint32_t EpisodeSeed() {
  const uint32_t seed = absl::GetFlag(FLAGS_seed);
  return seed == 0 ? env::kTestSeedBase : seed;  // CrowdNav++ test case 0
}

absl::Status RequireSvgOut() {
  const std::string out = absl::GetFlag(FLAGS_out);
  if (out.empty() || !absl::EndsWith(out, ".svg")) {
    return absl::InvalidArgumentError(
        absl::StrCat("--out=FILE.svg is required (the picture is an SVG), got \"", out, "\""));
  }
  return absl::OkStatus();
}

experiments::EpisodeTrace Trace(const Scene& scene, uint32_t seed) {
  env::CrowdEnv env(ToEnvParams(scene.config.env()), ToRewardParams(scene.config.reward()));
  return experiments::RecordEpisode(env, *scene.policy, seed);
}

std::string EpisodeTitle(const Scene& scene, const experiments::EpisodeTrace& trace) {
  return absl::StrFormat("%s | seed %u, %d humans: %s after %.2f s, return %.2f",
                         scene.label, trace.seed, scene.config.env().human_num(),
                         env::OutcomeName(trace.outcome), trace.frames.back().time,
                         trace.episode_return);
}

}  // namespace

absl::Status RunRenderEpisode(const CommandContext& context) {
  CROWDRL_RETURN_IF_ERROR(RequireSvgOut());
  CROWDRL_ASSIGN_OR_RETURN(Scene scene, LoadScene(context));
  const experiments::EpisodeTrace trace = Trace(scene, EpisodeSeed());
  experiments::EpisodeSvgOptions options;
  options.animate = absl::GetFlag(FLAGS_animate);
  options.title = EpisodeTitle(scene, trace);
  CROWDRL_RETURN_IF_ERROR(
      WriteText(absl::GetFlag(FLAGS_out), experiments::RenderEpisodeSvg(trace, options)));
  std::fprintf(stderr, "crowdrl render episode: %s (%zu steps, %s) written to %s\n",
               options.title.c_str(), trace.frames.size() - 1,
               options.animate ? "animated" : "static", absl::GetFlag(FLAGS_out).c_str());
  return absl::OkStatus();
}

absl::Status RunRenderRisk(const CommandContext& context) {
  CROWDRL_RETURN_IF_ERROR(RequireSvgOut());
  std::vector<double> sigmas;
  for (const std::string& s : absl::GetFlag(FLAGS_sigmas)) {
    double v = 0;
    if (!absl::SimpleAtod(s, &v) || !(v > 0) || v > 100) {
      return absl::InvalidArgumentError(
          absl::StrCat("--sigmas must be a comma list of values in (0, 100], got \"", s, "\""));
    }
    sigmas.push_back(v);
  }
  if (sigmas.empty() || sigmas.size() > 8) {
    return absl::InvalidArgumentError("--sigmas takes 1 to 8 values");
  }
  const int step = absl::GetFlag(FLAGS_step);
  std::vector<std::string> extra;
  const std::vector<std::string> humans = absl::GetFlag(FLAGS_humans);
  if (humans.size() > 1) return absl::InvalidArgumentError("--humans takes one count here");
  if (humans.size() == 1) extra.push_back("env.human_num=" + humans[0]);
  CROWDRL_ASSIGN_OR_RETURN(const v1::RunConfig config, ResolveRunConfig(context, extra));
  env::CrowdEnv env(ToEnvParams(config.env()), ToRewardParams(config.reward()));
  const int limit = static_cast<int>(config.env().time_limit() / config.env().time_step());
  if (step < 0 || step >= limit) {
    return absl::InvalidArgumentError(
        absl::StrCat("--step must be in [0, ", limit - 1, "] (the episode's steps), got ", step));
  }
  // The crowd does not react to the robot, so a robot standing still shows
  // the crowd of any policy at that step.
  env.Reset(EpisodeSeed());
  env::ZeroPolicy still;
  for (int i = 0; i < step && !env.done(); ++i) env.Step(still.Act(env));
  experiments::RiskScene scene;
  for (const env::AgentState& h : env.humans()) {
    scene.positions.push_back(h.position);
    scene.velocities.push_back(h.velocity);
    scene.radii.push_back(h.radius);
  }
  scene.robot_radius = config.env().robot().radius();
  scene.sensor_range = config.env().robot().sensor_range();
  scene.half_extent = config.env().circle_radius() + 1.0;
  CROWDRL_RETURN_IF_ERROR(WriteText(absl::GetFlag(FLAGS_out),
                                    experiments::RenderRiskFieldSvg(scene, sigmas)));
  std::fprintf(stderr,
               "crowdrl render risk: seed %u step %d, %zu humans, sigma %s written to %s\n",
               EpisodeSeed(), step, scene.positions.size(),
               absl::StrJoin(absl::GetFlag(FLAGS_sigmas), ",").c_str(),
               absl::GetFlag(FLAGS_out).c_str());
  return absl::OkStatus();
}

absl::Status RunReport(const CommandContext& context) {
  (void)context;
  experiments::ReportOptions options;
  options.dirs = absl::GetFlag(FLAGS_runs);
  options.out_path = absl::GetFlag(FLAGS_out);
  const std::string format = absl::GetFlag(FLAGS_format);
  if (format != "md" && format != "html") {
    return absl::InvalidArgumentError(absl::StrCat("--format must be md or html, got ", format));
  }
  options.html = format == "html";
  options.reference_csv = absl::GetFlag(FLAGS_reference);
  options.check = absl::GetFlag(FLAGS_check);
  options.render_episodes = absl::GetFlag(FLAGS_render_episodes);
  if (options.render_episodes < 0 || options.render_episodes > 20) {
    return absl::InvalidArgumentError("--render_episodes must be in [0, 20]");
  }
  options.render_episode = [](const experiments::RunInfo& run,
                              int index) -> absl::StatusOr<std::string> {
    CROWDRL_ASSIGN_OR_RETURN(const Scene scene,
                             SceneFromCheckpoint(run.checkpoint, CommandContext{}, {}));
    const v1::EvalConfig& ev = scene.config.eval();
    CROWDRL_ASSIGN_OR_RETURN(const std::vector<uint32_t> seeds,
                             env::EvaluationSeeds(EnumSpelling(ev.protocol()), index + 1));
    const experiments::EpisodeTrace trace = Trace(scene, seeds[index]);
    experiments::EpisodeSvgOptions o;
    o.title = absl::StrFormat("%s, test case %d (seed %u): %s after %.2f s", run.method, index,
                              trace.seed, env::OutcomeName(trace.outcome),
                              trace.frames.back().time);
    return experiments::RenderEpisodeSvg(trace, o);
  };
  CROWDRL_ASSIGN_OR_RETURN(const std::vector<std::string> written,
                           experiments::WriteReport(options));
  std::fprintf(stderr, "crowdrl report: %s %s\n", options.check ? "up to date:" : "wrote",
               absl::StrJoin(written, ", ").c_str());
  return absl::OkStatus();
}

}  // namespace crowdrl::cli
