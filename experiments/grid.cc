#include "experiments/grid.h"

#include <filesystem>
#include <set>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "common/proto_json.h"
#include "experiments/results.h"

namespace crowdrl::experiments {

namespace {
constexpr int kMaxCells = 10000;

std::string LastComponent(const std::string& path) {
  const size_t dot = path.rfind('.');
  return dot == std::string::npos ? path : path.substr(dot + 1);
}
}  // namespace

absl::StatusOr<GridParam> ParseGridParam(absl::string_view flag) {
  const size_t eq = flag.find('=');
  if (eq == absl::string_view::npos) {
    return absl::InvalidArgumentError(
        absl::StrCat("--param must look like path.to.field=v1,v2,..., got \"", flag, "\""));
  }
  GridParam param;
  param.path = std::string(absl::StripAsciiWhitespace(flag.substr(0, eq)));
  if (param.path.empty() || absl::StrContains(param.path, ' ')) {
    return absl::InvalidArgumentError(
        absl::StrCat("--param \"", flag, "\": the field path is empty or has spaces"));
  }
  if (param.path == "seed") {
    return absl::InvalidArgumentError(
        "--param seed=...: seeds are set with --seeds=N (seed, seed+1, ...)");
  }
  std::set<std::string> seen;
  for (absl::string_view v : absl::StrSplit(flag.substr(eq + 1), ',')) {
    const std::string value(absl::StripAsciiWhitespace(v));
    if (value.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("--param \"", flag, "\": empty value in the list"));
    }
    if (!seen.insert(value).second) {
      return absl::InvalidArgumentError(
          absl::StrCat("--param \"", flag, "\": value ", value, " appears twice"));
    }
    param.values.push_back(value);
  }
  return param;
}

std::vector<std::string> GridCell::Overrides() const {
  std::vector<std::string> out;
  for (const auto& [path, value] : assignments) out.push_back(absl::StrCat(path, "=", value));
  out.push_back(absl::StrCat("seed=", seed));
  return out;
}

std::string GridCell::DirName() const {
  std::string name = absl::StrFormat("%03d", index);
  for (const auto& [path, value] : assignments) {
    absl::StrAppend(&name, "-", LastComponent(path), "=", value);
  }
  absl::StrAppend(&name, "-seed=", seed);
  // Keep it one safe path component.
  for (char& c : name) {
    if (c == '/' || c == ' ' || c == '"' || c == '\'') c = '_';
  }
  return name;
}

std::string GridCell::GroupKey() const {
  std::vector<std::string> parts;
  for (const auto& [path, value] : assignments) {
    parts.push_back(absl::StrCat(LastComponent(path), "=", value));
  }
  return absl::StrJoin(parts, " ");
}

absl::StatusOr<std::vector<GridCell>> ExpandGrid(const std::vector<GridParam>& params,
                                                 int seeds, uint32_t base_seed) {
  if (seeds < 1 || seeds > 100) {
    return absl::InvalidArgumentError(absl::StrCat("--seeds must be in [1, 100], got ", seeds));
  }
  std::set<std::string> paths;
  int64_t total = seeds;
  for (const GridParam& p : params) {
    if (!paths.insert(p.path).second) {
      return absl::InvalidArgumentError(absl::StrCat("--param ", p.path, " is given twice"));
    }
    if (p.values.empty()) {
      return absl::InvalidArgumentError(absl::StrCat("--param ", p.path, " has no values"));
    }
    total *= static_cast<int64_t>(p.values.size());
    if (total > kMaxCells) {
      return absl::InvalidArgumentError(
          absl::StrCat("the grid has more than ", kMaxCells, " cells"));
    }
  }
  std::vector<GridCell> cells;
  cells.reserve(static_cast<size_t>(total));
  std::vector<size_t> digit(params.size(), 0);
  for (int64_t i = 0; i < total / seeds; ++i) {
    for (int s = 0; s < seeds; ++s) {
      GridCell cell;
      cell.index = static_cast<int>(cells.size());
      for (size_t p = 0; p < params.size(); ++p) {
        cell.assignments.emplace_back(params[p].path, params[p].values[digit[p]]);
      }
      cell.seed_index = s;
      cell.seed = base_seed + static_cast<uint32_t>(s);
      cells.push_back(std::move(cell));
    }
    // Odometer: the last parameter turns fastest.
    for (size_t p = params.size(); p-- > 0;) {
      if (++digit[p] < params[p].values.size()) break;
      digit[p] = 0;
    }
  }
  return cells;
}

const char* CellStateName(CellState state) {
  switch (state) {
    case CellState::kNew: return "new";
    case CellState::kPartial: return "partial";
    case CellState::kTrained: return "trained";
    case CellState::kDone: return "done";
  }
  return "?";
}

CellState InspectCell(const std::string& cell_dir, int64_t budget_env_steps) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_regular_file(cell_dir + "/cell.json", ec)) return CellState::kDone;
  if (NewestCheckpoint(cell_dir).empty()) return CellState::kNew;
  // A finished run: its summary says "ok" and the budget was reached. A run
  // stopped by a signal also writes "ok", with fewer env steps.
  v1::RunSummary summary;
  if (ReadProtoJson(cell_dir + "/summary.json", &summary).ok() && summary.status() == "ok" &&
      summary.env_steps() >= static_cast<double>(budget_env_steps)) {
    return CellState::kTrained;
  }
  return CellState::kPartial;
}

std::string GridDescription(const std::vector<GridParam>& params, int seeds,
                            uint32_t base_seed, const std::string& base_config_text) {
  std::string out = "# crowdrl grid: continue this directory only with the same grid\n";
  for (const GridParam& p : params) {
    absl::StrAppend(&out, "param ", p.path, "=", absl::StrJoin(p.values, ","), "\n");
  }
  absl::StrAppend(&out, "seeds ", seeds, "\nbase_seed ", base_seed, "\n");
  absl::StrAppend(&out, "# base config (after --config and --set):\n", base_config_text);
  return out;
}

}  // namespace crowdrl::experiments
