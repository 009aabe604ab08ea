// `crowdrl report`: one Markdown (figures as SVG files beside it) or
// self-contained HTML document about run and grid directories, with tables
// shaped like the paper's Tables 1-3 next to its published numbers, training
// curves and rendered episodes.
#ifndef CROWDRL_EXPERIMENTS_REPORT_H_
#define CROWDRL_EXPERIMENTS_REPORT_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "crowdrl/v1/config.pb.h"

namespace crowdrl::experiments {

// What the report knows about one training run directory.
struct RunInfo {
  std::string dir;
  v1::RunConfig config;     // config.textproto
  std::string method;       // e.g. "Const vel + HH Attn With Ours"
  std::string checkpoint;   // newest checkpoint ("" if none)
};

// The method name of a config in the paper's vocabulary: "DS-RNN" (policy
// dsrnn), "<Const vel|GST|Truth> + HH Attn" (predictor const_vel / gst / truth),
// "HH Attn, no prediction" (predictor none); "TGRF" for reward tgrf (with
// the network in brackets unless it is Const vel + HH Attn), " With Ours"
// appended for reward adaptive.
std::string MethodName(const v1::RunConfig& config);

struct ReportOptions {
  // Run directories (crowdrl train: config.textproto, curves.csv, eval.json,
  // optionally density.json from `crowdrl eval --humans=...`) and grid
  // directories (crowdrl grid: grid.txt, grid.csv, heatmaps).
  std::vector<std::string> dirs;
  // report.md or report.html. A Markdown file that already holds the lines
  // "<!-- crowdrl report: begin -->" and "<!-- crowdrl report: end -->" keeps
  // everything outside them: the report (without its title) replaces what is
  // between (a generated section of a hand-written page).
  std::string out_path;
  bool html = false;
  // Write nothing; fail (FAILED_PRECONDITION) when out_path or a figure
  // differs from what the report would be (a test that the committed tables
  // are generated from the committed runs).
  bool check = false;
  int render_episodes = 1;  // per method
  // A reference training curve drawn beside the runs' (CSV with env_steps,
  // mean_return, entropy_per_dim, value_loss: ../shared/reference/'s
  // CrowdNav++ logs); "" for none. Its per-dimension entropy is doubled to
  // compare with crowdrl's summed entropy.
  std::string reference_csv;
  std::string reference_name = "CrowdNav++ (reference)";
  // Renders test case `index` of a run as SVG (the CLI supplies it: it needs
  // the learned policy); may be empty, then no episodes are drawn.
  std::function<absl::StatusOr<std::string>(const RunInfo& run, int index)> render_episode;
};

// Writes the report (and, for Markdown, <out stem>_files/*.svg). Returns the
// paths written.
absl::StatusOr<std::vector<std::string>> WriteReport(const ReportOptions& options);

}  // namespace crowdrl::experiments

#endif  // CROWDRL_EXPERIMENTS_REPORT_H_
