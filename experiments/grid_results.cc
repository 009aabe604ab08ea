// WriteGridResults: the aggregate tables and heatmaps of a grid directory.
#include <algorithm>
#include <filesystem>
#include <map>
#include <optional>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "common/files.h"
#include "common/status_macros.h"
#include "experiments/grid.h"
#include "experiments/results.h"
#include "experiments/svg.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"
#include "absl/strings/match.h"

namespace crowdrl::experiments {

namespace {

// The metrics of the tables, in the paper's column order, then the rest.
constexpr Metric kTableMetrics[] = {kSr, kNt, kPl, kItr, kSd, kCollision, kTimeout, kReturn};

std::string CsvValue(double v) {
  return std::isfinite(v) ? absl::StrFormat("%.6g", v) : std::string();
}

}  // namespace

absl::StatusOr<GridResults> CollectGridResults(const std::string& out_dir,
                                               const std::vector<GridParam>& params,
                                               const std::vector<GridCell>& cells) {
  (void)params;
  GridResults out;
  // Read the finished cells; the human counts are the union of theirs.
  std::vector<std::optional<EvalFile>> evals(cells.size());
  for (size_t i = 0; i < cells.size(); ++i) {
    const std::string dir = absl::StrCat(out_dir, "/cells/", cells[i].DirName());
    if (!std::filesystem::exists(dir + "/cell.json")) continue;
    CROWDRL_ASSIGN_OR_RETURN(evals[i], ReadEvalFile(dir + "/eval.json"));
    ++out.finished;
    for (const EvalRow& r : evals[i]->rows) {
      if (std::find(out.humans.begin(), out.humans.end(), r.humans) == out.humans.end()) {
        out.humans.push_back(r.humans);
      }
    }
  }
  const std::vector<int> counts = out.humans.empty() ? std::vector<int>{0} : out.humans;
  std::map<std::pair<std::string, int>, size_t> index;
  for (size_t i = 0; i < cells.size(); ++i) {
    const GridCell& cell = cells[i];
    for (int h : counts) {
      const auto key = std::make_pair(cell.GroupKey(), h);
      auto it = index.find(key);
      if (it == index.end()) {
        GridGroup g;
        for (const auto& a : cell.assignments) g.values.push_back(a.second);
        g.humans = h;
        it = index.emplace(key, out.groups.size()).first;
        out.groups.push_back(std::move(g));
      }
      GridGroup& g = out.groups[it->second];
      ++g.cells;
      if (!evals[i].has_value()) continue;
      for (const EvalRow& r : evals[i]->rows) {
        if (r.humans != h) continue;
        g.rows.push_back(r);
        g.seeds.push_back(cell.seed);
        g.dirs.push_back(cell.DirName());
      }
    }
  }
  return out;
}

absl::StatusOr<std::string> WriteGridResults(const std::string& out_dir,
                                             const std::vector<GridParam>& params,
                                             const std::vector<GridCell>& cells) {
  CROWDRL_ASSIGN_OR_RETURN(const GridResults results,
                           CollectGridResults(out_dir, params, cells));
  const std::vector<GridGroup>& groups = results.groups;
  const std::vector<int>& humans_seen = results.humans;
  const int finished = results.finished;
  std::string cells_csv = "cell,dir";
  for (const GridParam& p : params) absl::StrAppend(&cells_csv, ",", p.path);
  absl::StrAppend(&cells_csv, ",seed,humans,episodes");
  for (Metric m : kTableMetrics) absl::StrAppend(&cells_csv, ",", MetricJsonKey(m));
  cells_csv += "\n";
  for (const GridGroup& g : groups) {
    for (size_t k = 0; k < g.rows.size(); ++k) {
      const EvalRow& r = g.rows[k];
      absl::StrAppend(&cells_csv, std::stoi(g.dirs[k].substr(0, g.dirs[k].find('-'))), ",",
                      g.dirs[k], ",", absl::StrJoin(g.values, ","), g.values.empty() ? "" : ",",
                      g.seeds[k], ",", r.humans, ",", r.episodes);
      for (Metric m : kTableMetrics) absl::StrAppend(&cells_csv, ",", CsvValue(r.m[m]));
      cells_csv += "\n";
    }
  }

  std::string csv;
  for (const GridParam& p : params) absl::StrAppend(&csv, p.path, ",");
  absl::StrAppend(&csv, "humans,seeds_done,seeds");
  for (Metric m : kTableMetrics) {
    const std::string k = MetricJsonKey(m);
    absl::StrAppend(&csv, ",", k, "_mean,", k, "_std,", k, "_min,", k, "_max");
  }
  csv += "\n";
  std::string md = "| ";
  for (const GridParam& p : params) {
    const size_t dot = p.path.rfind('.');
    absl::StrAppend(&md, dot == std::string::npos ? p.path : p.path.substr(dot + 1), " | ");
  }
  absl::StrAppend(&md, "humans | seeds |");
  for (Metric m : kTableMetrics) absl::StrAppend(&md, " ", MetricLabel(m), " |");
  md += "\n|";
  for (size_t i = 0; i < params.size() + 2 + std::size(kTableMetrics); ++i) md += "---|";
  md += "\n";
  std::map<std::pair<std::string, std::string>, std::pair<double, double>> heat;  // (r,c) -> SR, ITR
  for (const GridGroup& g : groups) {
    absl::StrAppend(&csv, absl::StrJoin(g.values, ","), g.values.empty() ? "" : ",", g.humans,
                    ",", g.rows.size(), ",", g.cells);
    md += "| ";
    for (const std::string& v : g.values) absl::StrAppend(&md, v, " | ");
    absl::StrAppend(&md, g.humans > 0 ? absl::StrCat(g.humans) : "-", " | ", g.rows.size(), "/",
                    g.cells, " |");
    for (Metric m : kTableMetrics) {
      std::vector<double> v;
      for (const EvalRow& r : g.rows) v.push_back(r.m[m]);
      const Spread s = SpreadOf(v);
      absl::StrAppend(&csv, ",", CsvValue(s.mean), ",", CsvValue(s.stddev), ",", CsvValue(s.min),
                      ",", CsvValue(s.max));
      absl::StrAppend(&md, " ", FormatSpread(m, s), " |");
      if (!humans_seen.empty() && g.humans == humans_seen.front() && params.size() <= 2) {
        auto& cell = heat[{g.values.empty() ? "" : g.values[0],
                           g.values.size() > 1 ? g.values[1] : ""}];
        if (m == kSr) cell.first = MetricDisplay(m, s.mean);
        if (m == kItr) cell.second = MetricDisplay(m, s.mean);
      }
    }
    csv += "\n";
    md += "\n";
  }
  absl::StrAppend(&md, "\n", finished, " of ", cells.size(),
                  " cells finished; ± is the sample standard deviation over seeds.\n");
  CROWDRL_RETURN_IF_ERROR(WriteFileAtomically(out_dir + "/grid_cells.csv", cells_csv));
  CROWDRL_RETURN_IF_ERROR(WriteFileAtomically(out_dir + "/grid.csv", csv));
  CROWDRL_RETURN_IF_ERROR(WriteFileAtomically(out_dir + "/grid.md", md));

  if (!params.empty() && params.size() <= 2 && !humans_seen.empty()) {
    const std::vector<std::string>& rows = params[0].values;
    const std::vector<std::string> cols =
        params.size() > 1 ? params[1].values : std::vector<std::string>{""};
    std::vector<std::vector<double>> sr(rows.size()), itr(rows.size());
    for (size_t i = 0; i < rows.size(); ++i) {
      for (const std::string& c : cols) {
        const auto it = heat.find({rows[i], c});
        sr[i].push_back(it == heat.end() ? std::nan("") : it->second.first);
        itr[i].push_back(it == heat.end() ? std::nan("") : it->second.second);
      }
    }
    HeatmapOptions o;
    o.row_label = params[0].path;
    o.column_label = params.size() > 1 ? params[1].path : "";
    o.title = absl::StrCat("SR (%), ", humans_seen.front(), " humans, mean over seeds");
    CROWDRL_RETURN_IF_ERROR(
        WriteFileAtomically(out_dir + "/heatmap_sr.svg", Heatmap(sr, rows, cols, o)));
    o.title = absl::StrCat("ITR (%), ", humans_seen.front(), " humans, mean over seeds");
    o.higher_is_better = false;
    CROWDRL_RETURN_IF_ERROR(
        WriteFileAtomically(out_dir + "/heatmap_itr.svg", Heatmap(itr, rows, cols, o)));
  }
  return md;
}

absl::StatusOr<GridSpec> ParseGridDescription(const std::string& text,
                                              const std::string& source) {
  GridSpec spec;
  bool have_seeds = false;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    if (absl::StartsWith(line, "param ")) {
      CROWDRL_ASSIGN_OR_RETURN(GridParam p, ParseGridParam(line.substr(6)));
      spec.params.push_back(std::move(p));
    } else if (absl::StartsWith(line, "seeds ")) {
      have_seeds = absl::SimpleAtoi(line.substr(6), &spec.seeds);
    } else if (absl::StartsWith(line, "base_seed ")) {
      if (!absl::SimpleAtoi(line.substr(10), &spec.base_seed)) have_seeds = false;
    }
  }
  if (spec.params.empty() || !have_seeds) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": not a crowdrl grid description (param / seeds lines)"));
  }
  return spec;
}

}  // namespace crowdrl::experiments
