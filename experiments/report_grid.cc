// `crowdrl report`'s grid section: Table 3 (or a generic grid table), the
// cells' training curves and the heatmaps.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "common/files.h"
#include "common/status_macros.h"
#include "config/config.h"
#include "config/enum_spelling.h"
#include "experiments/grid.h"
#include "experiments/report_parts.h"

namespace crowdrl::experiments {
namespace {

namespace fs = std::filesystem;

// Training curves of a grid, like the paper's Figs. 5-6: per value of the
// first parameter a row of two panels, episode return (with the reference
// curve over the same env steps, when given) and training success rate, one
// line per value of the others (seed 0 of each combination).
absl::Status GridCurves(Writer& w, const std::string& dir, const GridSpec& spec,
                        const std::vector<GridCell>& cells, const std::optional<Curves>& reference,
                        const std::string& reference_name) {
  std::vector<std::pair<std::vector<Series>, PlotOptions>> plots;
  for (const std::string& first : spec.params[0].values) {
    std::vector<Series> returns, successes;
    double max_env_steps = 0;
    for (const GridCell& cell : cells) {
      if (cell.seed_index != 0 || cell.assignments[0].second != first) continue;
      const std::string path = absl::StrCat(dir, "/cells/", cell.DirName(), "/curves.csv");
      if (!fs::exists(path)) continue;
      CROWDRL_ASSIGN_OR_RETURN(const Curves curves, ReadCurves(path));
      if (!curves.columns.count("mean_return") || !curves.columns.count("env_steps")) continue;
      std::vector<std::string> rest;
      for (size_t p = 1; p < cell.assignments.size(); ++p) {
        const std::string& path_p = cell.assignments[p].first;
        rest.push_back(absl::StrCat(path_p.substr(path_p.rfind('.') + 1), "=",
                                    cell.assignments[p].second));
      }
      const std::vector<double>& x = curves.columns.at("env_steps");
      if (!x.empty()) max_env_steps = std::max(max_env_steps, x.back());
      for (const char* column : {"mean_return", "success_rate"}) {
        if (!curves.columns.count(column)) continue;
        Series s;
        s.name = rest.empty() ? first : absl::StrJoin(rest, " ");
        s.x = x;
        s.y = Smooth(curves.columns.at(column), kSmoothUpdates);
        Thin(&s, kMaxPlotPoints);
        (std::string(column) == "mean_return" ? returns : successes).push_back(std::move(s));
      }
    }
    if (returns.empty()) continue;
    if (auto s = ReferenceSeries(reference, "mean_return", reference_name, max_env_steps)) {
      returns.push_back(*std::move(s));
    }
    const std::string& p0 = spec.params[0].path;
    const std::string value = absl::StrCat(p0.substr(p0.rfind('.') + 1), " = ", first);
    for (auto* series : {&returns, &successes}) {
      PlotOptions o;
      o.title =
          absl::StrCat(series == &returns ? "episode return, " : "training success rate, ", value);
      o.x_label = "env steps";
      o.width = 460;
      o.height = 300;
      plots.emplace_back(std::move(*series), o);
    }
  }
  if (plots.empty()) return absl::OkStatus();
  return w.Figure(absl::StrCat(SafeName(fs::path(dir).filename().string()), "_curves"),
                  PlotGrid(plots, 2),
                  absl::StrCat("training return and success rate of the cells of ", dir,
                               " (moving average of ", kSmoothUpdates, " updates)"));
}

}  // namespace

absl::Status GridSection(Writer& w, const std::string& dir, const std::optional<Curves>& reference,
                         const std::string& reference_name) {
  CROWDRL_ASSIGN_OR_RETURN(const std::string text, ReadFileToString(dir + "/grid.txt"));
  CROWDRL_ASSIGN_OR_RETURN(const GridSpec spec, ParseGridDescription(text, dir + "/grid.txt"));
  CROWDRL_ASSIGN_OR_RETURN(const std::vector<GridCell> cells,
                           ExpandGrid(spec.params, spec.seeds, spec.base_seed));
  CROWDRL_ASSIGN_OR_RETURN(const GridResults results,
                           CollectGridResults(dir, spec.params, cells));
  std::vector<std::string> names;
  for (const GridParam& p : spec.params) names.push_back(p.path);
  w.Heading(2, absl::StrCat("Grid ", dir));
  std::string budget;
  const absl::StatusOr<v1::RunConfig> base = ReadWrittenConfig(dir + "/base_config.textproto");
  if (base.ok()) {
    budget = absl::StrFormat(
        " Each cell: %s, policy.kind %s, %lld env steps, lr %g, %d humans; evaluation on %d "
        "test cases.",
        MethodName(*base), EnumSpelling(base->policy().kind()),
        static_cast<long long>(base->ppo().total_env_steps()), base->ppo().lr(),
        base->env().human_num(), base->eval().cases());
  }
  w.Paragraph(absl::StrFormat("Parameters %s, %d seed(s) each; %d of %zu cells finished.%s",
                              absl::StrJoin(names, " x "), spec.seeds, results.finished,
                              cells.size(), budget));
  const bool table3 = spec.params.size() == 2 && spec.params[0].path == "reward.adaptive.sigma" &&
                      spec.params[1].path == "reward.adaptive.decay_rate";
  Table t;
  for (const GridParam& p : spec.params) {
    const size_t dot = p.path.rfind('.');
    t.header.push_back(dot == std::string::npos ? p.path : p.path.substr(dot + 1));
  }
  t.header.push_back("humans");
  t.header.push_back("seeds");
  for (Metric m : kPaperMetrics) t.header.push_back(MetricLabel(m));
  if (table3) {
    for (Metric m : kPaperMetrics) t.header.push_back(absl::StrCat("paper ", MetricLabel(m)));
    t.caption = "Shaped like the paper's Table 3 (sigma x lambda); the paper's numbers (one "
                "seed, 20,820 iterations; the paper does not say which network) on the right. "
                "± is the sample standard deviation over seeds.";
  }
  for (const GridGroup& g : results.groups) {
    std::vector<std::string> row = g.values;
    row.push_back(g.humans > 0 ? absl::StrCat(g.humans) : "-");
    row.push_back(absl::StrCat(g.rows.size(), "/", g.cells));
    for (Metric m : kPaperMetrics) {
      std::vector<double> v;
      for (const EvalRow& r : g.rows) v.push_back(r.m[m]);
      row.push_back(FormatSpread(m, SpreadOf(v)));
    }
    if (table3) {
      const PaperRow* paper = nullptr;
      double sigma = 0, lambda = 0;
      if (absl::SimpleAtod(g.values[0], &sigma) && absl::SimpleAtod(g.values[1], &lambda)) {
        for (const PaperRow& r : PaperTable3()) {
          if (std::abs(r.sigma - sigma) < 1e-9 && std::abs(r.lambda - lambda) < 1e-9) paper = &r;
        }
      }
      for (Metric m : kPaperMetrics) {
        row.push_back(paper == nullptr ? "-"
                                       : PaperValue(PaperMetric(*paper, m), m));
      }
    }
    t.rows.push_back(std::move(row));
  }
  w.Emit(t);
  CROWDRL_RETURN_IF_ERROR(GridCurves(w, dir, spec, cells, reference, reference_name));
  for (const char* name : {"heatmap_sr", "heatmap_itr"}) {
    const std::string path = absl::StrCat(dir, "/", name, ".svg");
    if (!fs::exists(path)) continue;
    CROWDRL_ASSIGN_OR_RETURN(const std::string svg, ReadFileToString(path));
    CROWDRL_RETURN_IF_ERROR(
        w.Figure(absl::StrCat(SafeName(fs::path(dir).filename().string()), "_", name), svg,
                 absl::StrCat(name, " of ", dir)));
  }
  return absl::OkStatus();
}

}  // namespace crowdrl::experiments
