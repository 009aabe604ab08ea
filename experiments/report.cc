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
#include "common/files.h"
#include "common/proto_json.h"
#include "common/status_macros.h"
#include "config/config.h"
#include "config/enum_spelling.h"
#include "experiments/grid.h"
#include "experiments/paper_tables.h"
#include "experiments/report_parts.h"
#include "experiments/results.h"
#include "experiments/svg.h"

namespace crowdrl::experiments {

namespace fs = std::filesystem;

namespace {

// One run of a method group and what was read from it.
struct Run {
  RunInfo info;
  std::optional<EvalFile> eval;     // eval.json
  std::optional<EvalFile> density;  // density.json
  std::optional<EvalFile> validation;         // validation500.json (500 validation cases)
  std::optional<EvalFile> crowdnav_protocol;  // eval_crowdnav.json (--protocol=crowdnav)
  // episodes.csv (crowdrl eval --episodes_out): human count -> per-case results.
  std::map<int, std::vector<EpisodeRow>> episodes;
  std::optional<Curves> curves;
  double train_wall_s = std::nan("");
  double env_steps = std::nan("");
};

// Runs of one method with one network and budget: the seeds of a table row.
struct Group {
  std::string method;        // MethodName, plus what tells it from a group of the same name
  std::string paper_method;  // MethodName: the paper's row
  std::vector<Run> runs;
};

bool SameRow(const v1::RunConfig& a, const v1::RunConfig& b) {
  return MethodName(a) == MethodName(b) && a.policy().kind() == b.policy().kind() &&
         a.ppo().total_env_steps() == b.ppo().total_env_steps();
}

// Groups of one method name that differ in the network or budget get those
// in their names ("Const vel + HH Attn, crowdnav network, 3 M steps").
void NameGroups(std::vector<Group>* groups) {
  for (Group& g : *groups) {
    const v1::RunConfig& a = g.runs.front().info.config;
    bool network = false, budget = false;
    for (const Group& other : *groups) {
      const v1::RunConfig& b = other.runs.front().info.config;
      if (&other == &g || other.paper_method != g.paper_method) continue;
      network |= a.policy().kind() != b.policy().kind();
      budget |= a.ppo().total_env_steps() != b.ppo().total_env_steps();
    }
    g.method = g.paper_method;
    if (network) absl::StrAppend(&g.method, ", ", EnumSpelling(a.policy().kind()), " network");
    if (budget) {
      absl::StrAppendFormat(&g.method, ", %g M steps",
                            static_cast<double>(a.ppo().total_env_steps()) / 1e6);
    }
  }
}

const EvalRow* RowFor(const EvalFile& f, int humans) {
  for (const EvalRow& r : f.rows) {
    if (r.humans == humans) return &r;
  }
  return nullptr;
}

absl::StatusOr<Run> ReadRun(const std::string& dir) {
  Run run;
  run.info.dir = dir;
  CROWDRL_ASSIGN_OR_RETURN(run.info.config, ReadWrittenConfig(dir + "/config.textproto"));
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
  if (fs::exists(dir + "/validation500.json")) {
    CROWDRL_ASSIGN_OR_RETURN(run.validation, ReadEvalFile(dir + "/validation500.json"));
  }
  if (fs::exists(dir + "/episodes.csv")) {
    CROWDRL_ASSIGN_OR_RETURN(run.episodes, ReadEpisodesCsv(dir + "/episodes.csv"));
  }
  if (fs::exists(dir + "/eval_crowdnav.json")) {
    CROWDRL_ASSIGN_OR_RETURN(run.crowdnav_protocol, ReadEvalFile(dir + "/eval_crowdnav.json"));
  }
  if (fs::exists(dir + "/curves.csv")) {
    CROWDRL_ASSIGN_OR_RETURN(run.curves, ReadCurves(dir + "/curves.csv"));
  }
  if (fs::exists(dir + "/summary.json")) {
    v1::RunSummary summary;
    CROWDRL_RETURN_IF_ERROR(ReadProtoJson(dir + "/summary.json", &summary));
    run.env_steps = summary.env_steps();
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
  if (c.reward().kind() == v1::RewardConfig::ADAPTIVE) return "Ours";
  if (c.reward().kind() == v1::RewardConfig::TGRF) return "TGRF";
  return "GST + HH Attn";
}

std::string RunDetails(const Run& run) {
  const v1::RunConfig& c = run.info.config;
  return absl::StrFormat("%s, lr %g, seed %u", EnumSpelling(c.policy().kind()), c.ppo().lr(),
                         c.seed());
}

// The SR of `file` at `humans` with 3 decimals, "-" without one.
std::string SrAt(const std::optional<EvalFile>& file, int humans) {
  const EvalRow* row = file.has_value() ? RowFor(*file, humans) : nullptr;
  return row == nullptr ? "-" : absl::StrFormat("%.3f", row->m[kSr]);
}

// The run directories, grouped by method in the order given, and the grid
// directories.
absl::Status ReadInputs(const ReportOptions& options, std::vector<Group>* groups_out,
                        std::vector<std::string>* grids_out) {
  std::vector<Group>& groups = *groups_out;
  std::vector<std::string>& grids = *grids_out;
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
    auto it = std::find_if(groups.begin(), groups.end(), [&](const Group& g) {
      return SameRow(g.runs.front().info.config, run->info.config);
    });
    if (it == groups.end()) {
      groups.push_back(Group{run->info.method, run->info.method, {}});
      it = groups.end() - 1;
    }
    it->runs.push_back(std::move(*run));
  }
  NameGroups(&groups);
  return absl::OkStatus();
}

void RunsSection(Writer& w, const std::vector<Group>& groups) {
  w.Heading(2, "Runs");
  Table runs;
  runs.caption =
      "Every number below comes from these directories' files: eval.json (the test cases), "
      "density.json (10-30 humans), validation500.json (500 validation cases, seeds 425 + k, "
      "where checkpoints and settings are chosen) and eval_crowdnav.json (CrowdNav++'s test "
      "protocol: cases 0, 2, 4, ... twice each, the protocol of its published 0.88 and 0.92).";
  runs.header = {"run",
                 "method",
                 "network, lr, seed",
                 "products",
                 "humans",
                 "env steps",
                 "training wall time",
                 "eval cases",
                 "test SR",
                 "validation SR (500)",
                 "SR, CrowdNav++ protocol"};
  for (const Group& g : groups) {
    for (const Run& r : g.runs) {
      const int humans = r.info.config.env().human_num();
      runs.rows.push_back(
          {w.Link(r.info.dir), g.method, RunDetails(r),
           EnumSpelling(r.info.config.ppo().matmul_precision()), absl::StrCat(humans),
           std::isfinite(r.env_steps) ? absl::StrFormat("%.0f", r.env_steps) : "-",
           std::isfinite(r.train_wall_s) ? absl::StrFormat("%.0f s", r.train_wall_s) : "-",
           r.eval.has_value() ? absl::StrCat(r.eval->cases) : "-", SrAt(r.eval, humans),
           SrAt(r.validation, humans), SrAt(r.crowdnav_protocol, humans)});
    }
  }
  w.Emit(runs);
}

// Table 1: each method at its training crowd; the paper's metrics, then how
// the other episodes ended (the paper prints SR only), then the paper's row.
void Table1Section(Writer& w, const std::vector<Group>& groups) {
  constexpr Metric kOurs[] = {kSr, kNt, kPl, kItr, kSd, kCollision, kTimeout};
  Table t1;
  t1.caption =
      "Shaped like the paper's Table 1: each method at its training crowd size; collision and "
      "timeout rates beside (the paper does not print them).";
  t1.header = {"method", "humans", "seeds"};
  for (Metric m : kOurs) t1.header.push_back(MetricLabel(m));
  for (Metric m : kPaperMetrics) t1.header.push_back(absl::StrCat("paper ", MetricLabel(m)));
  t1.header.push_back("per seed: test SR / validation SR (500)");
  for (const Group& g : groups) {
    const int humans = g.runs.front().info.config.env().human_num();
    std::vector<double> values[kNumMetrics];
    std::vector<std::string> per_seed;
    int n = 0;
    for (const Run& r : g.runs) {
      const EvalRow* row = r.eval.has_value() ? RowFor(*r.eval, humans) : nullptr;
      if (row == nullptr) continue;
      ++n;
      for (Metric m : kOurs) values[m].push_back(row->m[m]);
      per_seed.push_back(absl::StrCat("s", r.info.config.seed(), ": ", SrAt(r.eval, humans), " / ",
                                      SrAt(r.validation, humans)));
    }
    std::vector<std::string> row = {g.method, absl::StrCat(humans), absl::StrCat(n)};
    for (Metric m : kOurs) row.push_back(FormatSpread(m, SpreadOf(values[m])));
    const PaperRow* paper = humans == 20 ? PaperTable1Row(g.paper_method.c_str()) : nullptr;
    for (Metric m : kPaperMetrics) {
      row.push_back(paper == nullptr ? "-"
                                     : PaperValue(PaperMetric(*paper, m), m));
    }
    row.push_back(absl::StrJoin(per_seed, ", "));
    t1.rows.push_back(std::move(row));
  }
  w.Heading(2, "Table 1: methods");
  w.Emit(t1);
}

// Table 2: the density sweep (density.json).
void Table2Section(Writer& w, const std::vector<Group>& groups) {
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

// The metric of run r at `humans`: eval.json at the training crowd, else
// density.json; NaN when neither has it.
double MetricAt(const Run& r, int humans, Metric m) {
  const EvalRow* row = nullptr;
  if (r.eval.has_value() && humans == r.info.config.env().human_num())
    row = RowFor(*r.eval, humans);
  if (row == nullptr && r.density.has_value()) row = RowFor(*r.density, humans);
  return row == nullptr ? std::nan("") : row->m[m];
}

// The group that differs from `g` only in the reward (kind `reward`), or null.
const Group* Counterpart(const std::vector<Group>& groups, const Group& g,
                         v1::RewardConfig::Kind reward) {
  const v1::RunConfig& a = g.runs.front().info.config;
  for (const Group& other : groups) {
    const v1::RunConfig& b = other.runs.front().info.config;
    if (b.reward().kind() == reward && b.policy().kind() == a.policy().kind() &&
        b.env().predictor() == a.env().predictor() && b.env().human_num() == a.env().human_num() &&
        b.ppo().total_env_steps() == a.ppo().total_env_steps()) {
      return &other;
    }
  }
  return nullptr;
}

std::string FormatDifference(Metric m, const Difference& d) {
  if (!std::isfinite(d.mean)) return "-";
  const double scale = MetricDisplay(m, 1.0);
  std::string out = absl::StrFormat("%+.1f", scale * d.mean);
  if (std::isfinite(d.lo))
    absl::StrAppendFormat(&out, " [%+.1f, %+.1f]", scale * d.lo, scale * d.hi);
  return out;
}

// Per seed pair (the same seed in both groups, both with episodes.csv at
// `humans` on the same cases): the SR difference with a paired bootstrap
// interval over the test cases, "s0: +1.6 [-1.2, +4.4]"; "-" without any.
std::string PairedBySeed(const Group& a, const Group& b, int humans) {
  std::vector<std::string> out;
  for (const Run& ra : a.runs) {
    for (const Run& rb : b.runs) {
      if (ra.info.config.seed() != rb.info.config.seed()) continue;
      const auto ea = ra.episodes.find(humans), eb = rb.episodes.find(humans);
      if (ea == ra.episodes.end() || eb == rb.episodes.end() ||
          ea->second.size() != eb->second.size()) {
        continue;
      }
      std::vector<double> sa, sb;
      bool same_cases = true;
      for (size_t i = 0; i < ea->second.size(); ++i) {
        same_cases &= ea->second[i].seed == eb->second[i].seed;
        sa.push_back(ea->second[i].success ? 1.0 : 0.0);
        sb.push_back(eb->second[i].success ? 1.0 : 0.0);
      }
      absl::StatusOr<Difference> d = PairedBootstrap(sa, sb);
      if (!same_cases || !d.ok()) continue;
      out.push_back(absl::StrCat("s", ra.info.config.seed(), ": ", FormatDifference(kSr, *d)));
    }
  }
  return out.empty() ? "-" : absl::StrJoin(out, ", ");
}

// The paper's claim, read off the SR interval: its adaptive reward succeeds
// more often than the fixed one and than TGRF.
std::string Verdict(const Difference& sr) {
  if (sr.n_a < 2 || sr.n_b < 2) return "not settled: fewer than 2 seeds a side";
  if (sr.lo > 0.0) return "reproduced (the interval is above 0)";
  if (sr.hi < 0.0) return "reversed (the interval is below 0)";
  return "not reproduced (the interval holds 0)";
}

// Adaptive minus fixed (and minus TGRF) at 20 and 30 humans: the paper's
// claims as differences over seeds with 95 % intervals.
void ClaimsSection(Writer& w, const std::vector<Group>& groups) {
  Table t;
  t.caption =
      "The paper's claim is that its adaptive reward (With Ours) beats the fixed `crowdnav` "
      "reward and TGRF. Each row is a difference of means over seeds, adaptive minus the other "
      "(SR, collision and ITR in percentage points), with its 95 % confidence interval by "
      "Welch's t over the seeds (no interval with fewer than 2 seeds a side). The verdict "
      "reads the SR interval. The last column pairs the runs of one seed on the same 500 test "
      "cases: their SR difference with a 95 % paired bootstrap interval over the cases "
      "(10,000 resamples; episodes.csv), which says how much of a difference the cases alone "
      "would make, not how much another seed would.";
  t.header = {"comparison", "humans",    "seeds",   "ΔSR (pp)", "Δcollision (pp)",
              "ΔITR (pp)",  "verdict",   "per seed: ΔSR (pp), paired bootstrap over cases"};
  for (const Group& g : groups) {
    if (g.runs.front().info.config.reward().kind() != v1::RewardConfig::ADAPTIVE) continue;
    for (v1::RewardConfig::Kind other : {v1::RewardConfig::CROWDNAV, v1::RewardConfig::TGRF}) {
      const Group* base = Counterpart(groups, g, other);
      if (base == nullptr) continue;
      for (int humans : {20, 30}) {
        Difference d[kNumMetrics];
        for (Metric m : {kSr, kCollision, kItr}) {
          std::vector<double> a, b;
          for (const Run& r : g.runs) a.push_back(MetricAt(r, humans, m));
          for (const Run& r : base->runs) b.push_back(MetricAt(r, humans, m));
          d[m] = WelchDifference(a, b);
        }
        if (d[kSr].n_a == 0 || d[kSr].n_b == 0) continue;
        t.rows.push_back({absl::StrCat(g.method, " − ", base->method), absl::StrCat(humans),
                          absl::StrCat(d[kSr].n_a, " vs ", d[kSr].n_b),
                          FormatDifference(kSr, d[kSr]),
                          FormatDifference(kCollision, d[kCollision]),
                          FormatDifference(kItr, d[kItr]), Verdict(d[kSr]),
                          PairedBySeed(g, *base, humans)});
      }
    }
  }
  if (t.rows.empty()) return;
  w.Heading(2, "The claim: adaptive against fixed and TGRF");
  w.Emit(t);
}

// The reference curve (--reference), its entropy summed over the 2 action
// dimensions like crowdrl's; none without the option.
absl::StatusOr<std::optional<Curves>> ReadReference(const ReportOptions& options) {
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
  return reference;
}

absl::Status CurvesSection(Writer& w, const std::vector<Group>& groups,
                           const std::optional<Curves>& reference, const ReportOptions& options) {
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
    if (auto s = ReferenceSeries(reference, ref_column, options.reference_name)) {
      series.push_back(*std::move(s));
    }
    PlotOptions o;
    o.title = label;
    o.x_label = "env steps";
    o.width = 620;
    o.height = 340;
    plots.emplace_back(std::move(series), o);
  }
  return w.Figure("curves", PlotGrid(plots, 2), "training curves");
}

absl::Status EpisodesSection(Writer& w, const std::vector<Group>& groups,
                             const ReportOptions& options) {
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
  return absl::OkStatus();
}

}  // namespace

std::optional<Series> ReferenceSeries(const std::optional<Curves>& reference,
                                      const std::string& column, const std::string& name,
                                      double max_env_steps) {
  if (!reference.has_value() || reference->columns.count(column) == 0) return std::nullopt;
  const std::vector<double>& x = reference->columns.at("env_steps");
  const std::vector<double> y = Smooth(reference->columns.at(column), kSmoothUpdates / 20 + 1);
  Series s;
  s.name = name;
  for (size_t i = 0; i < x.size() && i < y.size(); ++i) {
    if (x[i] > max_env_steps) break;
    s.x.push_back(x[i]);
    s.y.push_back(y[i]);
  }
  if (s.x.empty()) return std::nullopt;
  Thin(&s, kMaxPlotPoints);
  return s;
}

std::string MethodName(const v1::RunConfig& config) {
  std::string net;
  if (config.policy().kind() == v1::PolicyConfig::DSRNN) {
    net = "DS-RNN";
  } else if (config.env().predictor() == v1::EnvConfig::CONST_VEL) {
    net = "Const vel + HH Attn";
  } else if (config.env().predictor() == v1::EnvConfig::GST) {
    net = "GST + HH Attn";
  } else if (config.env().predictor() == v1::EnvConfig::TRUTH) {
    net = "Truth + HH Attn";
  } else {
    net = "HH Attn, no prediction";
  }
  if (config.reward().kind() == v1::RewardConfig::TGRF) {
    return net == "Const vel + HH Attn" ? "TGRF" : absl::StrCat("TGRF (", net, ")");
  }
  if (config.reward().kind() == v1::RewardConfig::ADAPTIVE) return net + " With Ours";
  return net;
}

absl::StatusOr<std::vector<std::string>> WriteReport(const ReportOptions& options) {
  if (options.dirs.empty()) return absl::InvalidArgumentError("--runs: no directories given");
  if (options.out_path.empty()) return absl::InvalidArgumentError("--out=FILE is required");
  std::vector<Group> groups;
  std::vector<std::string> grids;
  CROWDRL_RETURN_IF_ERROR(ReadInputs(options, &groups, &grids));
  CROWDRL_ASSIGN_OR_RETURN(const std::optional<Curves> reference, ReadReference(options));
  Writer w(options);
  // No date: the same runs give the same bytes (a test compares them).
  if (!w.embedded()) w.Heading(1, "crowdrl report");
  w.Paragraph(absl::StrCat("Generated by `crowdrl report` from ", options.dirs.size(),
                           " directories (listed under Runs). Rates and ITR in %, NT in s, PL "
                           "and SD in m (NT and PL over successful episodes, the paper's "
                           "definition); ± is the sample standard deviation over seeds. The "
                           "paper's numbers are one seed each, after 20,820 PPO iterations "
                           "(about 10 M env steps), with its full-size network."));
  if (!groups.empty()) {
    Table1Section(w, groups);
    Table2Section(w, groups);
    ClaimsSection(w, groups);
  }
  for (const std::string& dir : grids) {
    CROWDRL_RETURN_IF_ERROR(GridSection(w, dir, reference, options.reference_name));
  }
  if (!groups.empty()) {
    CROWDRL_RETURN_IF_ERROR(CurvesSection(w, groups, reference, options));
    RunsSection(w, groups);
  }
  if (!groups.empty() && options.render_episode && options.render_episodes > 0) {
    CROWDRL_RETURN_IF_ERROR(EpisodesSection(w, groups, options));
  }
  return w.Finish();
}

}  // namespace crowdrl::experiments
