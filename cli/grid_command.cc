// crowdrl grid: one training run + evaluation per cell of a parameter grid,
// each a child `crowdrl train` / `crowdrl eval` in <out>/cells/<cell>/.
// Resumable: finished cells are skipped, interrupted ones continue from their
// newest checkpoint; a cell is locked (flock on cells/<cell>.lock) while a
// grid process runs it, and its learner locks the run directory, so parallel
// invocations (e.g. Kubernetes Indexed Job pods with --cell) never run the
// same cell twice at once.
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "cli/commands.h"
#include "cli/flags.h"
#include "cli/process.h"
#include "common/file_lock.h"
#include "common/files.h"
#include "common/proto_json.h"
#include "common/mutex.h"
#include "common/signals.h"
#include "common/status_macros.h"
#include "common/stopwatch.h"
#include "common/utc_time.h"
#include "config/config.h"
#include "experiments/grid.h"
#include "experiments/results.h"

namespace crowdrl::cli {
namespace {

using Clock = SteadyClock;
using experiments::CellState;
using experiments::GridCell;
using experiments::GridParam;

struct GridRun {
  std::string out;
  std::string base_config_path;
  int64_t budget = 0;
  std::vector<std::string> eval_humans;  // --humans of the evaluations
  std::vector<GridCell> cells;
  std::vector<GridParam> params;
  int total_selected = 0;
  Mutex mu;  // also serializes the progress output and the aggregate files
  int done ABSL_GUARDED_BY(mu) = 0;
  int running ABSL_GUARDED_BY(mu) = 0;
  int failed ABSL_GUARDED_BY(mu) = 0;
  int skipped_busy ABSL_GUARDED_BY(mu) = 0;
  std::vector<std::string> failures ABSL_GUARDED_BY(mu);
};

// Trains (or resumes) and evaluates one cell; writes cell.json last.
absl::Status RunCell(GridRun& run, const GridCell& cell) {
  const std::string dir = absl::StrCat(run.out, "/cells/", cell.DirName());
  const CellState state = experiments::InspectCell(dir, run.budget);
  if (state == CellState::kDone) return absl::OkStatus();
  if (state == CellState::kNew) {
    // Leftovers of a run that died before its first checkpoint: start over.
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
    if (ec) return absl::InternalError(absl::StrCat("cannot clear ", dir, ": ", ec.message()));
  }
  CROWDRL_RETURN_IF_ERROR(MakeDirectories(dir));
  ChildOptions child;
  child.log_path = dir + "/grid.log";
  const std::string exe = SelfExe();
  const Clock::time_point start = Clock::now();
  if (state != CellState::kTrained) {
    std::vector<std::string> args = {exe, "train", "--run_dir=" + dir, "--skip_eval",
                                     absl::StrCat("--actors=", absl::GetFlag(FLAGS_actors)),
                                     absl::StrCat("--torch_threads=",
                                                  absl::GetFlag(FLAGS_torch_threads))};
    if (state == CellState::kPartial) {
      args.push_back("--resume");
    } else {
      args.push_back("--config=" + run.base_config_path);
    }
    for (const std::string& o : cell.Overrides()) {
      args.push_back("--set");
      args.push_back(o);
    }
    CROWDRL_RETURN_IF_ERROR(RunChild(args, child));
    if (StopRequested()) return absl::CancelledError("stopped");
  }
  const double train_s = SecondsSince(start);
  // The best checkpoint when the learner kept one (checkpoint.best_window).
  absl::StatusOr<experiments::ResolvedCheckpoint> resolved = experiments::ResolveCheckpoint(dir);
  if (!resolved.ok()) {
    return absl::InternalError(absl::StrCat("training left no checkpoint in ", dir));
  }
  const std::string checkpoint = resolved->path;
  std::vector<std::string> eval = {exe, "eval", "--checkpoint=" + checkpoint,
                                   "--out=" + dir + "/eval.json"};
  if (!run.eval_humans.empty()) {
    eval.push_back("--humans=" + absl::StrJoin(run.eval_humans, ","));
  }
  const Clock::time_point eval_start = Clock::now();
  CROWDRL_RETURN_IF_ERROR(RunChild(eval, child));
  if (StopRequested()) return absl::CancelledError("stopped");
  CROWDRL_RETURN_IF_ERROR(experiments::ReadEvalFile(dir + "/eval.json").status());

  v1::GridCellResult done;
  done.set_index(cell.index);
  done.set_dir(cell.DirName());
  done.set_seed(cell.seed);
  for (const auto& [path, value] : cell.assignments) (*done.mutable_assignments())[path] = value;
  done.set_started_as(experiments::CellStateName(state));
  done.set_train_wall_s(train_s);
  done.set_eval_wall_s(SecondsSince(eval_start));
  done.set_checkpoint(checkpoint);
  done.set_checkpoint_kind(resolved->which);
  done.set_finished_utc(UtcNow("%Y-%m-%dT%H:%M:%SZ"));
  return WriteProtoJson(dir + "/cell.json", done);
}

void Worker(GridRun& run, const std::vector<int>& order, std::atomic<size_t>& next) {
  while (!StopRequested()) {
    const size_t k = next.fetch_add(1);
    if (k >= order.size()) return;
    const GridCell& cell = run.cells[order[k]];
    const std::string dir = absl::StrCat(run.out, "/cells/", cell.DirName());
    // Another grid process runs this cell, or the training of a killed grid
    // is still checkpointing in it (its learner holds learner.lock).
    absl::StatusOr<std::unique_ptr<FileLock>> lock =
        FileLock::TryAcquire(absl::StrCat(run.out, "/cells/", cell.DirName(), ".lock"));
    if (!lock.ok() || FileLockHeld(dir + "/learner.lock")) {
      MutexLock l(&run.mu);
      ++run.skipped_busy;
      std::fprintf(stderr,
                   "crowdrl grid: cell %d is being run by another process; skipped (run the "
                   "grid again once it is done)\n",
                   cell.index);
      continue;
    }
    const CellState state = experiments::InspectCell(dir, run.budget);
    {
      MutexLock l(&run.mu);
      ++run.running;
      std::fprintf(stderr, "crowdrl grid: cell %d (of %zu) %s (%s seed %u): %s; log %s/grid.log\n",
                   cell.index, run.cells.size(), cell.DirName().c_str(),
                   cell.GroupKey().c_str(), cell.seed,
                   state == CellState::kNew       ? "training"
                   : state == CellState::kPartial ? "resuming from its newest checkpoint"
                                                  : "training finished; evaluating",
                   dir.c_str());
    }
    const Clock::time_point start = Clock::now();
    const absl::Status status = RunCell(run, cell);
    MutexLock l(&run.mu);
    --run.running;
    if (status.ok()) {
      ++run.done;
      std::string line = absl::StrFormat("crowdrl grid: cell %d finished in %s", cell.index,
                                         Duration(SecondsSince(start)));
      const auto eval = experiments::ReadEvalFile(dir + "/eval.json");
      if (eval.ok()) {
        const experiments::EvalRow& r = eval->rows.front();
        absl::StrAppend(&line,
                        absl::StrFormat(": %d humans SR %.1f%%, ITR %.2f%%", r.humans,
                                        100 * r.m[experiments::kSr],
                                        100 * r.m[experiments::kItr]));
      }
      absl::StrAppend(&line, absl::StrFormat(" | %d/%d done, %d running", run.done,
                                             run.total_selected, run.running));
      std::fprintf(stderr, "%s\n", line.c_str());
      const auto written = experiments::WriteGridResults(run.out, run.params, run.cells);
      if (!written.ok()) {
        std::fprintf(stderr, "crowdrl grid: writing the aggregate: %s\n",
                     std::string(written.status().message()).c_str());
      }
    } else if (!StopRequested()) {
      ++run.failed;
      run.failures.push_back(absl::StrCat("cell ", cell.index, ": ", status.message()));
      std::fprintf(stderr, "crowdrl grid: cell %d failed: %s\n", cell.index,
                   std::string(status.message()).c_str());
    }
  }
}

}  // namespace

absl::Status RunGrid(const CommandContext& context) {
  InstallStopSignalHandlers();
  const std::string out = absl::GetFlag(FLAGS_out);
  if (out.empty()) return absl::InvalidArgumentError("--out=DIR (the grid directory) is required");
  if (context.params.empty()) {
    return absl::InvalidArgumentError("give at least one --param path.to.field=v1,v2,...");
  }
  const int parallel = absl::GetFlag(FLAGS_parallel);
  if (parallel < 1 || parallel > 64) {
    return absl::InvalidArgumentError(absl::StrCat("--parallel must be in [1, 64], got ", parallel));
  }
  std::vector<GridParam> params;
  for (const std::string& flag : context.params) {
    CROWDRL_ASSIGN_OR_RETURN(GridParam p, experiments::ParseGridParam(flag));
    params.push_back(std::move(p));
  }
  // --cases and --first_seed become the cells' eval.cases / eval.first_seed:
  // `crowdrl eval --checkpoint` reads them from the checkpoint's config.
  std::vector<std::string> extra;
  if (absl::GetFlag(FLAGS_cases) > 0) {
    extra.push_back(absl::StrCat("eval.cases=", absl::GetFlag(FLAGS_cases)));
  }
  if (absl::GetFlag(FLAGS_first_seed) >= 0) {
    extra.push_back(absl::StrCat("eval.first_seed=", absl::GetFlag(FLAGS_first_seed)));
  }
  CROWDRL_ASSIGN_OR_RETURN(const v1::RunConfig base, ResolveRunConfig(context, extra));
  const std::vector<std::string> eval_humans = absl::GetFlag(FLAGS_humans);
  CROWDRL_ASSIGN_OR_RETURN(
      std::vector<GridCell> cells,
      experiments::ExpandGrid(params, absl::GetFlag(FLAGS_seeds), base.seed()));
  // Every cell's config must be valid before anything runs.
  const int actors = absl::GetFlag(FLAGS_actors);
  for (const GridCell& cell : cells) {
    absl::StatusOr<v1::RunConfig> c = OverrideRunConfig(base, cell.Overrides());
    if (c.ok() && (actors < 1 || c->ppo().num_envs() % actors != 0)) {
      c = absl::InvalidArgumentError(absl::StrCat("ppo.num_envs (", c->ppo().num_envs(),
                                                  ") must be a multiple of --actors (", actors,
                                                  ")"));
    }
    if (!c.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("cell ", cell.index, " (", cell.GroupKey(), "): ", c.status().message()));
    }
  }
  const int only = absl::GetFlag(FLAGS_cell);
  if (only < -1 || only >= static_cast<int>(cells.size())) {
    return absl::InvalidArgumentError(absl::StrCat("--cell must be in [0, ", cells.size() - 1,
                                                   "] (or -1 for all), got ", only));
  }

  CROWDRL_RETURN_IF_ERROR(MakeDirectories(out + "/cells"));
  const std::string base_text = ConfigToText(base);
  std::string description = experiments::GridDescription(
      params, absl::GetFlag(FLAGS_seeds), base.seed(), base_text);
  if (!eval_humans.empty()) {
    absl::StrAppend(&description, "eval_humans ", absl::StrJoin(eval_humans, ","), "\n");
  }
  const std::string description_path = out + "/grid.txt";
  if (std::filesystem::exists(description_path)) {
    CROWDRL_ASSIGN_OR_RETURN(const std::string existing, ReadFileToString(description_path));
    if (existing != description) {
      return absl::FailedPreconditionError(absl::StrCat(
          out, " holds a different grid (", description_path,
          "): continue it with the same --config, --set, --param and --seeds, or choose "
          "another --out"));
    }
  } else {
    CROWDRL_RETURN_IF_ERROR(WriteFileAtomically(description_path, description));
  }
  GridRun run;
  run.out = out;
  run.base_config_path = out + "/base_config.textproto";
  CROWDRL_RETURN_IF_ERROR(WriteFileAtomically(run.base_config_path, base_text));
  run.budget = base.ppo().total_env_steps();
  run.eval_humans = eval_humans;
  run.cells = cells;
  run.params = params;

  std::vector<int> order;
  int counts[4] = {0, 0, 0, 0};
  for (const GridCell& cell : cells) {
    if (only >= 0 && cell.index != only) continue;
    const CellState s = experiments::InspectCell(
        absl::StrCat(out, "/cells/", cell.DirName()), run.budget);
    ++counts[static_cast<int>(s)];
    if (s != CellState::kDone) order.push_back(cell.index);
  }
  run.total_selected = static_cast<int>(order.size());
  std::fprintf(stderr,
               "crowdrl grid: %zu cells in %s; %s: %d done, %d partial, %d trained, %d new; "
               "running %zu, %d at a time, %d actors each\n",
               cells.size(), out.c_str(), only >= 0 ? absl::StrCat("cell ", only).c_str() : "all",
               counts[3], counts[1], counts[2], counts[0], order.size(), parallel, actors);
  std::atomic<size_t> next{0};
  std::vector<std::thread> workers;
  for (int i = 0; i < std::min<int>(parallel, std::max<size_t>(order.size(), 1)); ++i) {
    workers.emplace_back([&run, &order, &next] { Worker(run, order, next); });
  }
  for (std::thread& t : workers) t.join();

  CROWDRL_ASSIGN_OR_RETURN(const std::string table,
                           experiments::WriteGridResults(out, params, cells));
  std::printf("%s", table.c_str());
  std::fflush(stdout);
  if (StopRequested()) {
    std::fprintf(stderr, "crowdrl grid: stopped; run the same command again to continue\n");
    return absl::OkStatus();
  }
  std::fprintf(stderr,
               "crowdrl grid: %s/grid.md, grid.csv, grid_cells.csv%s written\n", out.c_str(),
               params.size() <= 2 ? ", heatmap_sr.svg, heatmap_itr.svg" : "");
  MutexLock lock(&run.mu);  // the workers have ended; the lock is for the checker
  if (run.skipped_busy > 0) {
    std::fprintf(stderr,
                 "crowdrl grid: %d cells were busy in another process and skipped; run the "
                 "same command again when they are done\n",
                 run.skipped_busy);
  }
  if (!run.failures.empty()) {
    return absl::InternalError(absl::StrCat(run.failures.size(), " cells failed (rerun to retry): ",
                                            absl::StrJoin(run.failures, "; ")));
  }
  return absl::OkStatus();
}

}  // namespace crowdrl::cli
