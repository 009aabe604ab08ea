#include "experiments/report.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>

#include "absl/status/status.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "common/config.h"
#include "common/files.h"
#include "common/status_macros.h"
#include "common/utc_time.h"
#include "experiments/grid.h"
#include "experiments/paper_tables.h"
#include "experiments/results.h"
#include "experiments/svg.h"

namespace crowdrl::experiments {

namespace fs = std::filesystem;

namespace {

constexpr Metric kPaperMetrics[] = {kSr, kNt, kPl, kItr, kSd};
constexpr int kSmoothUpdates = 25;
constexpr size_t kMaxPlotPoints = 400;

struct Table {
  std::string caption;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};

// As the paper prints them: SR with one decimal, everything else with two.
std::string PaperValue(double v, Metric m) {
  if (!std::isfinite(v)) return "-";
  return m == kSr ? absl::StrFormat("%.1f", v) : absl::StrFormat("%.2f", v);
}

double PaperMetric(const PaperRow& r, Metric m) {
  switch (m) {
    case kSr: return r.sr;
    case kNt: return r.nt;
    case kPl: return r.pl;
    case kItr: return r.itr;
    case kSd: return r.sd;
    default: return std::nan("");
  }
}

std::string StripProlog(const std::string& svg) {
  const size_t pos = svg.find("<svg");
  return pos == std::string::npos ? svg : svg.substr(pos);
}

std::string HtmlEscapeText(const std::string& s) { return XmlEscape(s); }

// One run of a method group and what was read from it.
struct Run {
  RunInfo info;
  std::optional<EvalFile> eval;     // eval.json
  std::optional<EvalFile> density;  // density.json
  std::optional<Curves> curves;
  double train_wall_s = std::nan("");
  double env_steps = std::nan("");
};

struct Group {
  std::string method;
  std::vector<Run> runs;
};

// A moving average over `window` points (shorter at the start).
std::vector<double> Smooth(const std::vector<double>& v, int window) {
  std::vector<double> out(v.size(), std::nan(""));
  double sum = 0.0;
  int count = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    if (std::isfinite(v[i])) sum += v[i], ++count;
    if (i >= static_cast<size_t>(window) && std::isfinite(v[i - window])) {
      sum -= v[i - window], --count;
    }
    if (count > 0) out[i] = sum / count;
  }
  return out;
}

// Keeps at most `max_points` evenly spaced points (and the last one).
void Thin(Series* s, size_t max_points) {
  const size_t n = std::min(s->x.size(), s->y.size());
  if (n <= max_points) return;
  std::vector<double> x, y;
  const double stride = static_cast<double>(n - 1) / static_cast<double>(max_points - 1);
  for (size_t i = 0; i < max_points; ++i) {
    const size_t k = std::min(n - 1, static_cast<size_t>(std::llround(i * stride)));
    x.push_back(s->x[k]);
    y.push_back(s->y[k]);
  }
  s->x = std::move(x);
  s->y = std::move(y);
}

const EvalRow* RowFor(const EvalFile& f, int humans) {
  for (const EvalRow& r : f.rows) {
    if (r.humans == humans) return &r;
  }
  return nullptr;
}

class Writer {
 public:
  Writer(const ReportOptions& o) : o_(o) {
    const fs::path out(o.out_path);
    files_dir_ = (out.parent_path() / (out.stem().string() + "_files")).string();
    files_rel_ = out.stem().string() + "_files";
  }

  void Heading(int level, const std::string& text) {
    if (o_.html) {
      absl::StrAppend(&doc_, "<h", level, ">", HtmlEscapeText(text), "</h", level, ">\n");
    } else {
      absl::StrAppend(&doc_, std::string(level, '#'), " ", text, "\n\n");
    }
  }
  void Paragraph(const std::string& text) {
    if (o_.html) {
      absl::StrAppend(&doc_, "<p>", HtmlEscapeText(text), "</p>\n");
    } else {
      absl::StrAppend(&doc_, text, "\n\n");
    }
  }
  void Emit(const Table& t) {
    if (!t.caption.empty()) Paragraph(t.caption);
    if (o_.html) {
      doc_ += "<table>\n<tr>";
      for (const auto& h : t.header) absl::StrAppend(&doc_, "<th>", HtmlEscapeText(h), "</th>");
      doc_ += "</tr>\n";
      for (const auto& row : t.rows) {
        doc_ += "<tr>";
        for (const auto& c : row) absl::StrAppend(&doc_, "<td>", HtmlEscapeText(c), "</td>");
        doc_ += "</tr>\n";
      }
      doc_ += "</table>\n";
      return;
    }
    absl::StrAppend(&doc_, "| ", absl::StrJoin(t.header, " | "), " |\n|");
    for (size_t i = 0; i < t.header.size(); ++i) doc_ += "---|";
    doc_ += "\n";
    for (const auto& row : t.rows) absl::StrAppend(&doc_, "| ", absl::StrJoin(row, " | "), " |\n");
    doc_ += "\n";
  }
  // Embeds (HTML) or writes and links (Markdown) one SVG picture.
  absl::Status Figure(const std::string& name, const std::string& svg, const std::string& alt) {
    if (o_.html) {
      absl::StrAppend(&doc_, "<figure>", StripProlog(svg), "<figcaption>", HtmlEscapeText(alt),
                      "</figcaption></figure>\n");
      return absl::OkStatus();
    }
    CROWDRL_RETURN_IF_ERROR(MakeDirectories(files_dir_));
    const std::string path = files_dir_ + "/" + name + ".svg";
    CROWDRL_RETURN_IF_ERROR(WriteFileAtomically(path, svg));
    written_.push_back(path);
    absl::StrAppend(&doc_, "![", alt, "](", files_rel_, "/", name, ".svg)\n\n");
    return absl::OkStatus();
  }
  absl::StatusOr<std::vector<std::string>> Finish() {
    std::string text = doc_;
    if (o_.html) {
      text = absl::StrCat(
          "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>crowdrl report</title>\n"
          "<style>body{font-family:sans-serif;max-width:1300px;margin:2em auto;padding:0 1em}"
          "table{border-collapse:collapse;margin:0.5em 0 1.5em}td,th{border:1px solid #ccc;"
          "padding:3px 8px;text-align:right}th{background:#f2f2f2}figure{margin:1em 0}"
          "</style></head><body>\n",
          doc_, "</body></html>\n");
    }
    CROWDRL_RETURN_IF_ERROR(WriteFileAtomically(o_.out_path, text));
    written_.insert(written_.begin(), o_.out_path);
    return written_;
  }

 private:
  const ReportOptions& o_;
  std::string files_dir_, files_rel_;
  std::string doc_;
  std::vector<std::string> written_;
};

std::string SafeName(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) ? static_cast<char>(std::tolower(c)) : '_';
  return out;
}

absl::StatusOr<Run> ReadRun(const std::string& dir) {
  Run run;
  run.info.dir = dir;
  CROWDRL_ASSIGN_OR_RETURN(run.info.config, LoadRunConfig(dir + "/config.textproto", {}));
  run.info.method = MethodName(run.info.config);
  // The checkpoint the run's own eval used: best.pt when kept, else newest.
  if (absl::StatusOr<ResolvedCheckpoint> c = ResolveCheckpoint(dir); c.ok()) {
    run.info.checkpoint = c->path;
  }
  if (fs::exists(dir + "/eval.json")) {
    CROWDRL_ASSIGN_OR_RETURN(run.eval, ReadEvalFile(dir + "/eval.json"));
  }
  if (fs::exists(dir + "/density.json")) {
    CROWDRL_ASSIGN_OR_RETURN(run.density, ReadEvalFile(dir + "/density.json"));
  }
  if (fs::exists(dir + "/curves.csv")) {
    CROWDRL_ASSIGN_OR_RETURN(run.curves, ReadCurves(dir + "/curves.csv"));
  }
  if (fs::exists(dir + "/summary.json")) {
    CROWDRL_ASSIGN_OR_RETURN(const JsonObject summary, ReadJsonObject(dir + "/summary.json"));
    run.env_steps = summary.Number("env_steps");
  }
  if (run.curves.has_value() && run.curves->columns.count("wall_time_s") &&
      !run.curves->columns["wall_time_s"].empty()) {
    run.train_wall_s = run.curves->columns["wall_time_s"].back();
  }
  if (!std::isfinite(run.env_steps) && run.curves.has_value() &&
      run.curves->columns.count("env_steps") && !run.curves->columns["env_steps"].empty()) {
    run.env_steps = run.curves->columns["env_steps"].back();
  }
  return run;
}

// "Ours" / "TGRF" / "GST + HH Attn": the paper's Table 2 method a run compares to.
const char* Table2Family(const v1::RunConfig& c) {
  if (c.reward().kind() == "adaptive") return "Ours";
  if (c.reward().kind() == "tgrf") return "TGRF";
  return "GST + HH Attn";
}

// Training curves of a grid, like the paper's Figs. 5-6: one panel per value
// of the first parameter, one line per value of the others (seed 0 of each
// combination), episode return against env steps.
absl::Status GridCurves(Writer& w, const std::string& dir, const GridSpec& spec,
                        const std::vector<GridCell>& cells) {
  std::vector<std::pair<std::vector<Series>, PlotOptions>> plots;
  for (const std::string& first : spec.params[0].values) {
    std::vector<Series> series;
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
      Series s;
      s.name = rest.empty() ? first : absl::StrJoin(rest, " ");
      s.x = curves.columns.at("env_steps");
      s.y = Smooth(curves.columns.at("mean_return"), kSmoothUpdates);
      Thin(&s, kMaxPlotPoints);
      series.push_back(std::move(s));
    }
    if (series.empty()) continue;
    PlotOptions o;
    const std::string& p0 = spec.params[0].path;
    o.title = absl::StrCat("episode return, ", p0.substr(p0.rfind('.') + 1), " = ", first);
    o.x_label = "env steps";
    o.width = 460;
    o.height = 300;
    plots.emplace_back(std::move(series), o);
  }
  if (plots.empty()) return absl::OkStatus();
  return w.Figure(absl::StrCat(SafeName(fs::path(dir).filename().string()), "_curves"),
                  PlotGrid(plots, 2),
                  absl::StrCat("training return of the cells of ", dir, " (moving average of ",
                               kSmoothUpdates, " updates)"));
}

// Table 3 (or a generic grid table) and the heatmaps of one grid directory.
absl::Status GridSection(Writer& w, const std::string& dir) {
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
  const absl::StatusOr<v1::RunConfig> base = LoadRunConfig(dir + "/base_config.textproto", {});
  if (base.ok()) {
    budget = absl::StrFormat(
        " Each cell: %s, policy.kind %s, %lld env steps, lr %g, %d humans; evaluation on %d "
        "test cases.",
        MethodName(*base), base->policy().kind(),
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
  CROWDRL_RETURN_IF_ERROR(GridCurves(w, dir, spec, cells));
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

std::string RunDetails(const Run& run) {
  const v1::RunConfig& c = run.info.config;
  return absl::StrFormat("%s, lr %g, seed %u", c.policy().kind(), c.ppo().lr(), c.seed());
}

}  // namespace

std::string MethodName(const v1::RunConfig& config) {
  std::string net;
  if (config.policy().kind() == "dsrnn") {
    net = "DS-RNN";
  } else if (config.env().predictor() == "const_vel") {
    net = "Const vel + HH Attn";
  } else if (config.env().predictor() == "truth") {
    net = "Truth + HH Attn";
  } else {
    net = "HH Attn, no prediction";
  }
  if (config.reward().kind() == "tgrf") {
    return net == "Const vel + HH Attn" ? "TGRF" : absl::StrCat("TGRF (", net, ")");
  }
  if (config.reward().kind() == "adaptive") return net + " With Ours";
  return net;
}

absl::StatusOr<std::vector<std::string>> WriteReport(const ReportOptions& options) {
  if (options.dirs.empty()) return absl::InvalidArgumentError("--runs: no directories given");
  if (options.out_path.empty()) return absl::InvalidArgumentError("--out=FILE is required");
  Writer w(options);
  std::vector<Group> groups;
  std::vector<std::string> grids;
  for (const std::string& dir : options.dirs) {
    if (fs::exists(dir + "/grid.txt")) {
      grids.push_back(dir);
      continue;
    }
    if (!fs::exists(dir + "/config.textproto")) {
      return absl::NotFoundError(absl::StrCat(
          dir, " is neither a run directory (config.textproto) nor a grid (grid.txt)"));
    }
    absl::StatusOr<Run> run = ReadRun(dir);
    if (!run.ok()) {
      return absl::Status(run.status().code(),
                          absl::StrCat(dir, ": ", run.status().message()));
    }
    auto it = std::find_if(groups.begin(), groups.end(),
                           [&](const Group& g) { return g.method == run->info.method; });
    if (it == groups.end()) {
      groups.push_back(Group{run->info.method, {}});
      it = groups.end() - 1;
    }
    it->runs.push_back(std::move(*run));
  }
  const std::string stamp = UtcNow("%Y-%m-%d %H:%M UTC");
  w.Heading(1, "crowdrl report");
  w.Paragraph(absl::StrCat("Generated ", stamp, " by `crowdrl report` from ",
                           absl::StrJoin(options.dirs, ", "),
                           ". Rates and ITR in %, NT in s, PL and SD in m; ± is the sample "
                           "standard deviation over seeds. The paper's numbers are one seed "
                           "each, after 20,820 PPO iterations (about 10 M env steps)."));
  if (!groups.empty()) {
    w.Heading(2, "Runs");
    Table runs;
    runs.header = {"run", "method", "network, lr, seed", "humans", "env steps",
                   "training wall time", "eval cases"};
    for (const Group& g : groups) {
      for (const Run& r : g.runs) {
        runs.rows.push_back(
            {r.info.dir, g.method, RunDetails(r), absl::StrCat(r.info.config.env().human_num()),
             std::isfinite(r.env_steps) ? absl::StrFormat("%.0f", r.env_steps) : "-",
             std::isfinite(r.train_wall_s) ? absl::StrFormat("%.0f s", r.train_wall_s) : "-",
             r.eval.has_value() ? absl::StrCat(r.eval->cases) : "-"});
      }
    }
    w.Emit(runs);

    // Table 1: each method at its training crowd.
    Table t1;
    t1.caption = "Shaped like the paper's Table 1: each method at its training crowd size.";
    t1.header = {"method", "humans", "seeds"};
    for (Metric m : kPaperMetrics) t1.header.push_back(MetricLabel(m));
    for (Metric m : kPaperMetrics) t1.header.push_back(absl::StrCat("paper ", MetricLabel(m)));
    for (const Group& g : groups) {
      const int humans = g.runs.front().info.config.env().human_num();
      std::vector<double> values[kNumMetrics];
      int n = 0;
      for (const Run& r : g.runs) {
        const EvalRow* row = r.eval.has_value() ? RowFor(*r.eval, humans) : nullptr;
        if (row == nullptr) continue;
        ++n;
        for (Metric m : kPaperMetrics) values[m].push_back(row->m[m]);
      }
      std::vector<std::string> row = {g.method, absl::StrCat(humans), absl::StrCat(n)};
      for (Metric m : kPaperMetrics) row.push_back(FormatSpread(m, SpreadOf(values[m])));
      const PaperRow* paper = humans == 20 ? PaperTable1Row(g.method.c_str()) : nullptr;
      for (Metric m : kPaperMetrics) {
        row.push_back(paper == nullptr ? "-"
                                       : PaperValue(PaperMetric(*paper, m), m));
      }
      t1.rows.push_back(std::move(row));
    }
    w.Heading(2, "Table 1: methods");
    w.Emit(t1);

    // Table 2: the density sweep (density.json).
    Table t2;
    t2.header = {"humans", "density (1/m²)", "method", "seeds"};
    for (Metric m : {kSr, kNt, kPl, kItr}) t2.header.push_back(MetricLabel(m));
    t2.header.push_back("paper method");
    for (Metric m : {kSr, kNt, kPl, kItr}) {
      t2.header.push_back(absl::StrCat("paper ", MetricLabel(m)));
    }
    std::vector<int> counts;
    for (const Group& g : groups) {
      for (const Run& r : g.runs) {
        if (!r.density.has_value()) continue;
        for (const EvalRow& row : r.density->rows) {
          if (std::find(counts.begin(), counts.end(), row.humans) == counts.end()) {
            counts.push_back(row.humans);
          }
        }
      }
    }
    std::sort(counts.rbegin(), counts.rend());
    for (int h : counts) {
      for (const Group& g : groups) {
        std::vector<double> values[kNumMetrics];
        int n = 0;
        double density = std::nan("");
        for (const Run& r : g.runs) {
          const EvalRow* row = r.density.has_value() ? RowFor(*r.density, h) : nullptr;
          if (row == nullptr) continue;
          ++n;
          density = row->density_per_m2;
          for (Metric m : {kSr, kNt, kPl, kItr}) values[m].push_back(row->m[m]);
        }
        if (n == 0) continue;
        const char* family = Table2Family(g.runs.front().info.config);
        std::vector<std::string> row = {absl::StrCat(h), absl::StrFormat("%.3f", density),
                                        g.method, absl::StrCat(n)};
        for (Metric m : {kSr, kNt, kPl, kItr}) row.push_back(FormatSpread(m, SpreadOf(values[m])));
        const PaperRow* paper = nullptr;
        for (const PaperRow& p : PaperTable2()) {
          if (p.humans == h && std::string(p.method) == family) paper = &p;
        }
        row.push_back(paper == nullptr ? "-" : family);
        for (Metric m : {kSr, kNt, kPl, kItr}) {
          row.push_back(paper == nullptr ? "-"
                                         : PaperValue(PaperMetric(*paper, m), m));
        }
        t2.rows.push_back(std::move(row));
      }
    }
    if (!t2.rows.empty()) {
      w.Heading(2, "Table 2: crowd density");
      t2.caption =
          "Shaped like the paper's Table 2: checkpoints trained at one crowd size, evaluated "
          "at others (density.json: crowdrl eval --checkpoint=... --humans=10,15,20,25,30). "
          "Density = humans / 144 m². The paper's rows are its GST + HH Attn, TGRF and Ours "
          "models, the nearest of which is shown.";
      w.Emit(t2);
    }
  }
  for (const std::string& dir : grids) CROWDRL_RETURN_IF_ERROR(GridSection(w, dir));

  std::optional<Curves> reference;
  if (!options.reference_csv.empty()) {
    CROWDRL_ASSIGN_OR_RETURN(reference, ReadCurves(options.reference_csv));
    for (const char* column : {"env_steps", "mean_return", "entropy_per_dim", "value_loss"}) {
      if (reference->columns.count(column) == 0) {
        return absl::InvalidArgumentError(
            absl::StrCat(options.reference_csv, ": no column ", column));
      }
    }
    std::vector<double>& entropy = reference->columns.at("entropy_per_dim");
    for (double& e : entropy) e *= 2.0;  // per dimension -> summed over the 2 dimensions
  }
  if (!groups.empty()) {
    w.Heading(2, "Training curves");
    w.Paragraph(absl::StrFormat(
        "Per update, from each run's curves.csv, against env steps; moving average over %d "
        "updates. One line per run%s.",
        kSmoothUpdates,
        reference.has_value()
            ? absl::StrCat("; ", options.reference_name, " from ", options.reference_csv,
                           " (its entropy per dimension doubled, its return without r_pred)")
            : ""));
    const std::vector<std::pair<const char*, const char*>> panels = {
        {"mean_return", "episode return"},
        {"success_rate", "training success rate"},
        {"value_loss", "value loss"},
        {"policy_loss", "policy loss"},
        {"entropy", "entropy"},
        {"explained_variance", "explained variance"}};
    std::vector<std::pair<std::vector<Series>, PlotOptions>> plots;
    for (const auto& [column, label] : panels) {
      std::vector<Series> series;
      for (const Group& g : groups) {
        for (const Run& r : g.runs) {
          if (!r.curves.has_value() || !r.curves->columns.count(column)) continue;
          Series s;
          s.name = absl::StrCat(g.method, " (seed ", r.info.config.seed(), ")");
          s.x = r.curves->columns.at("env_steps");
          s.y = Smooth(r.curves->columns.at(column), kSmoothUpdates);
          Thin(&s, kMaxPlotPoints);
          series.push_back(std::move(s));
        }
      }
      const std::string ref_column = std::string(column) == "entropy" ? "entropy_per_dim" : column;
      if (reference.has_value() && reference->columns.count(ref_column) != 0) {
        Series s;
        s.name = options.reference_name;
        s.x = reference->columns.at("env_steps");
        s.y = Smooth(reference->columns.at(ref_column), kSmoothUpdates / 20 + 1);
        Thin(&s, kMaxPlotPoints);
        series.push_back(std::move(s));
      }
      PlotOptions o;
      o.title = label;
      o.x_label = "env steps";
      o.width = 620;
      o.height = 340;
      plots.emplace_back(std::move(series), o);
    }
    CROWDRL_RETURN_IF_ERROR(w.Figure("curves", PlotGrid(plots, 2), "training curves"));
  }

  if (!groups.empty() && options.render_episode && options.render_episodes > 0) {
    w.Heading(2, "Episodes");
    w.Paragraph(
        "Test cases of each method's first run (deterministic policy), animated: robot "
        "yellow, humans in sensor range blue, out of range red, predicted positions orange.");
    for (const Group& g : groups) {
      const Run& r = g.runs.front();
      if (r.info.checkpoint.empty()) continue;
      for (int i = 0; i < options.render_episodes; ++i) {
        CROWDRL_ASSIGN_OR_RETURN(const std::string svg, options.render_episode(r.info, i));
        CROWDRL_RETURN_IF_ERROR(w.Figure(absl::StrCat("episode_", SafeName(g.method), "_", i), svg,
                                         absl::StrCat(g.method, ", test case ", i)));
      }
    }
  }
  return w.Finish();
}

}  // namespace crowdrl::experiments
