// Grid experiments (`crowdrl grid`): the cartesian product of config
// parameters x seeds, one training run + evaluation per cell, each in its
// own run directory under <out>/cells/. This header is the pure part: parsing
// the --param flags, expanding the cells, naming their directories and
// deciding what a cell still needs. The process orchestration is in
// cli/experiment_commands.cc.
#ifndef CROWDRL_EXPERIMENTS_GRID_H_
#define CROWDRL_EXPERIMENTS_GRID_H_

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "experiments/results.h"

namespace crowdrl::experiments {

// One --param flag: a config field path and the values it takes, in order.
struct GridParam {
  std::string path;                 // e.g. "reward.adaptive.sigma"
  std::vector<std::string> values;  // e.g. {"2", "6", "8", "10"}
};

// Parses "path=v1,v2,...": a non-empty path without spaces, at least one
// value, no empty or repeated values.
absl::StatusOr<GridParam> ParseGridParam(absl::string_view flag);

struct GridCell {
  int index = 0;  // 0-based, in expansion order
  // (path, value) per parameter, in --param order.
  std::vector<std::pair<std::string, std::string>> assignments;
  int seed_index = 0;  // 0 .. seeds-1
  uint32_t seed = 0;   // base seed + seed_index
  // The --set overrides that make this cell: assignments, then "seed=S".
  std::vector<std::string> Overrides() const;
  // The directory name under cells/: "007-sigma=6-decay_rate=0.1-seed=1"
  // (the last path component of each parameter).
  std::string DirName() const;
  // "sigma=6 decay_rate=0.1" (no seed): the group this cell averages into.
  std::string GroupKey() const;
};

// The cells of the grid: the first parameter varies slowest, the seed
// fastest. At most 10,000 cells; the parameters' paths must differ and may
// not be "seed" (use `seeds`).
absl::StatusOr<std::vector<GridCell>> ExpandGrid(const std::vector<GridParam>& params,
                                                 int seeds, uint32_t base_seed);

// What a cell directory holds, from its files:
//   kNew      nothing usable (no checkpoint): train from scratch;
//   kPartial  a checkpoint but training did not finish: train --resume;
//   kTrained  training finished (summary.json "ok" at the budget), no result:
//             evaluate only;
//   kDone     cell.json exists: skip.
enum class CellState { kNew, kPartial, kTrained, kDone };
const char* CellStateName(CellState state);
CellState InspectCell(const std::string& cell_dir, int64_t budget_env_steps);

// The canonical description of a grid, stored as <out>/grid.txt: a grid
// directory is only continued with the same description.
std::string GridDescription(const std::vector<GridParam>& params, int seeds,
                            uint32_t base_seed, const std::string& base_config_text);

// Parses GridDescription's text back (the grid of a directory, for reports).
struct GridSpec {
  std::vector<GridParam> params;
  int seeds = 1;
  uint32_t base_seed = 0;
};
absl::StatusOr<GridSpec> ParseGridDescription(const std::string& text, const std::string& source);

// The finished cells' evaluation rows, grouped by parameter values and human
// count, in expansion order. Every combination is present (with no rows when
// none of its cells has finished); `humans` is 0 while no cell has finished.
struct GridGroup {
  std::vector<std::string> values;  // one per parameter
  int humans = 0;
  int cells = 0;              // cells of this group (= seeds)
  std::vector<EvalRow> rows;  // one per finished seed
  std::vector<uint32_t> seeds;  // of the rows
  std::vector<std::string> dirs;  // cell directory names of the rows
};
struct GridResults {
  std::vector<GridGroup> groups;
  std::vector<int> humans;  // the human counts seen, in order
  int finished = 0;
};
absl::StatusOr<GridResults> CollectGridResults(const std::string& out_dir,
                                               const std::vector<GridParam>& params,
                                               const std::vector<GridCell>& cells);

// The aggregate of a grid's finished cells (those with cell.json and a
// readable eval.json), written into out_dir:
//   grid_cells.csv  one row per finished cell and human count;
//   grid.csv        one row per parameter combination and human count: seeds
//                   finished, then mean, std, min, max of every metric;
//   grid.md         the same as a Markdown table, "mean ± std" (std over
//                   seeds, sample, n - 1);
//   heatmap_sr.svg, heatmap_itr.svg  SR and ITR means (%) over the first two
//                   parameters (rows: the first), at the first human count;
//                   written for one or two parameters.
// Returns the Markdown table.
absl::StatusOr<std::string> WriteGridResults(const std::string& out_dir,
                                             const std::vector<GridParam>& params,
                                             const std::vector<GridCell>& cells);

}  // namespace crowdrl::experiments

#endif  // CROWDRL_EXPERIMENTS_GRID_H_
