#include "experiments/results.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <numeric>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "common/csv.h"
#include "common/files.h"
#include "common/proto_json.h"
#include "common/status_macros.h"

namespace crowdrl::experiments {

const char* MetricJsonKey(Metric m) {
  switch (m) {
    case kSr: return "success_rate";
    case kCollision: return "collision_rate";
    case kTimeout: return "timeout_rate";
    case kNt: return "navigation_time_s";
    case kPl: return "path_length_m";
    case kItr: return "intrusion_time_ratio";
    case kSd: return "social_distance_m";
    case kReturn: return "mean_return";
    case kNumMetrics: break;
  }
  return "";
}

const char* MetricLabel(Metric m) {
  switch (m) {
    case kSr: return "SR (%)";
    case kCollision: return "collision (%)";
    case kTimeout: return "timeout (%)";
    case kNt: return "NT (s)";
    case kPl: return "PL (m)";
    case kItr: return "ITR (%)";
    case kSd: return "SD (m)";
    case kReturn: return "return";
    case kNumMetrics: break;
  }
  return "";
}

double MetricDisplay(Metric m, double value) {
  switch (m) {
    case kSr:
    case kCollision:
    case kTimeout:
    case kItr:
      return 100.0 * value;
    default:
      return value;
  }
}

namespace {

// The EvalRow field that holds `m`: results.proto names it MetricJsonKey(m),
// an optional double (ResultsTest.EveryMetricIsAnOptionalDoubleOfEvalRow).
const google::protobuf::FieldDescriptor* MetricField(Metric m) {
  return v1::EvalRow::descriptor()->FindFieldByName(MetricJsonKey(m));
}

// The row's value of `m`, NaN when absent.
double RowMetric(const v1::EvalRow& r, Metric m) {
  const google::protobuf::Reflection* reflection = r.GetReflection();
  const google::protobuf::FieldDescriptor* field = MetricField(m);
  return reflection->HasField(r, field) ? reflection->GetDouble(r, field) : std::nan("");
}

}  // namespace

void SetEvalMetrics(const env::EvalMetrics& m, v1::EvalRow* row) {
  std::array<double, kNumMetrics> values{};
  values[kSr] = m.success_rate;
  values[kCollision] = m.collision_rate;
  values[kTimeout] = m.timeout_rate;
  values[kNt] = m.nav_time;
  values[kPl] = m.path_length;
  values[kItr] = m.intrusion_ratio;
  values[kSd] = m.social_distance;
  values[kReturn] = m.mean_return;
  const google::protobuf::Reflection* reflection = row->GetReflection();
  for (int k = 0; k < kNumMetrics; ++k) {
    // An undefined value (NaN) stays absent.
    if (std::isfinite(values[k])) {
      reflection->SetDouble(row, MetricField(static_cast<Metric>(k)), values[k]);
    }
  }
}

absl::StatusOr<EvalFile> ReadEvalFile(const std::string& path) {
  v1::EvalResult proto;
  CROWDRL_RETURN_IF_ERROR(ReadProtoJson(path, &proto));
  EvalFile file;
  file.robot_policy = proto.robot_policy();
  file.protocol = proto.protocol();
  file.cases = proto.cases();
  for (const v1::EvalRow& r : proto.results()) {
    EvalRow row;
    row.humans = r.humans();
    row.density_per_m2 = r.density_per_m2();
    row.episodes = r.episodes();
    for (int m = 0; m < kNumMetrics; ++m) row.m[m] = RowMetric(r, static_cast<Metric>(m));
    // 0 humans is a valid evaluation (the robot alone).
    if (row.humans < 0 || !std::isfinite(row.m[kSr])) {
      return absl::InvalidArgumentError(
          absl::StrCat(path, ": a results[] entry lacks humans or success_rate"));
    }
    file.rows.push_back(row);
  }
  if (file.rows.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": no results[] entries"));
  }
  return file;
}

Spread SpreadOf(const std::vector<double>& values) {
  std::vector<double> v;
  for (double x : values) {
    if (std::isfinite(x)) v.push_back(x);
  }
  Spread s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / s.n;
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  if (s.n >= 2) {
    double ss = 0.0;
    for (double x : v) ss += (x - s.mean) * (x - s.mean);
    s.stddev = std::sqrt(ss / (s.n - 1));
  }
  return s;
}

double StudentT975(int df) {
  // Tabulated to 3 decimals (df 1-30), then at 40, 60, 120 and 1000.
  static constexpr double kSmall[] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306,
                                      2.262,  2.228, 2.201, 2.179, 2.160, 2.145, 2.131, 2.120,
                                      2.110,  2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
                                      2.060,  2.056, 2.052, 2.048, 2.045, 2.042};
  if (df < 1) return std::nan("");
  if (df <= 30) return kSmall[df - 1];
  struct Knot {
    int df;
    double t;
  };
  static constexpr Knot kLarge[] = {
      {30, 2.042}, {40, 2.021}, {60, 2.000}, {120, 1.980}, {1000, 1.960}};
  if (df >= 1000) return 1.960;
  for (size_t i = 1; i < std::size(kLarge); ++i) {
    if (df <= kLarge[i].df) {
      // Interpolated in 1/df, in which t is close to linear.
      const double x0 = 1.0 / kLarge[i - 1].df, x1 = 1.0 / kLarge[i].df, x = 1.0 / df;
      return kLarge[i - 1].t + (kLarge[i].t - kLarge[i - 1].t) * (x - x0) / (x1 - x0);
    }
  }
  return 1.960;
}

Difference WelchDifference(const std::vector<double>& a, const std::vector<double>& b) {
  const Spread sa = SpreadOf(a), sb = SpreadOf(b);
  Difference d;
  d.n_a = sa.n;
  d.n_b = sb.n;
  if (sa.n == 0 || sb.n == 0) return d;
  d.mean = sa.mean - sb.mean;
  if (sa.n < 2 || sb.n < 2) return d;
  const double va = sa.stddev * sa.stddev / sa.n, vb = sb.stddev * sb.stddev / sb.n;
  const double se = std::sqrt(va + vb);
  if (se == 0.0) {
    d.lo = d.hi = d.mean;
    return d;
  }
  const double df = (va + vb) * (va + vb) / (va * va / (sa.n - 1) + vb * vb / (sb.n - 1));
  const double t = StudentT975(std::max(1, static_cast<int>(std::floor(df))));
  d.lo = d.mean - t * se;
  d.hi = d.mean + t * se;
  return d;
}

absl::StatusOr<Difference> PairedBootstrap(const std::vector<double>& a,
                                           const std::vector<double>& b, int resamples) {
  if (a.empty() || a.size() != b.size() || resamples < 2) {
    return absl::InvalidArgumentError(absl::StrCat("paired bootstrap: ", a.size(), " against ",
                                                   b.size(), " cases, ", resamples, " resamples"));
  }
  const size_t n = a.size();
  std::vector<double> diff(n);
  for (size_t i = 0; i < n; ++i) diff[i] = a[i] - b[i];
  Difference d;
  d.n_a = d.n_b = static_cast<int>(n);
  d.mean = std::accumulate(diff.begin(), diff.end(), 0.0) / static_cast<double>(n);
  // splitmix64: a fixed, library-independent stream (the modulo's bias is
  // below 1e-16 for any case count).
  uint64_t state = 0x243F6A8885A308D3ull;
  auto next = [&state]() {
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  };
  std::vector<double> means(static_cast<size_t>(resamples));
  for (double& m : means) {
    double sum = 0.0;
    for (size_t i = 0; i < n; ++i) sum += diff[next() % n];
    m = sum / static_cast<double>(n);
  }
  std::sort(means.begin(), means.end());
  const auto at = [&](double q) {
    const size_t k = static_cast<size_t>(std::floor(q * (resamples - 1) + 0.5));
    return means[std::min(k, means.size() - 1)];
  };
  d.lo = at(0.025);
  d.hi = at(0.975);
  return d;
}

std::string EpisodesCsvRows(int humans, const std::vector<env::EpisodeSummary>& episodes) {
  std::string out;
  for (size_t k = 0; k < episodes.size(); ++k) {
    const env::EpisodeSummary& e = episodes[k];
    absl::StrAppendFormat(&out, "%d,%d,%u,%d,%d,%d,%d,%.6g,%.6g,%d,%.6g\n", humans,
                          static_cast<int>(k), e.seed, e.outcome == env::Outcome::kReachGoal,
                          e.outcome == env::Outcome::kCollision,
                          e.outcome != env::Outcome::kReachGoal &&
                              e.outcome != env::Outcome::kCollision,
                          e.steps, e.nav_time, e.path_length, e.intrusion_steps,
                          e.episode_return);
  }
  return out;
}

absl::StatusOr<std::map<int, std::vector<EpisodeRow>>> ReadEpisodesCsv(const std::string& path) {
  const std::vector<std::string> header = absl::StrSplit(kEpisodesCsvHeader, ',');
  CROWDRL_ASSIGN_OR_RETURN(const CsvTable table, ReadNumericCsvFile(path, header));
  std::map<int, std::vector<EpisodeRow>> out;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const std::vector<double>& v = table.rows[r];
    EpisodeRow e;
    e.humans = static_cast<int>(v[0]);
    e.index = static_cast<int>(v[1]);
    e.seed = static_cast<uint32_t>(v[2]);
    e.success = v[3] != 0.0;
    e.collision = v[4] != 0.0;
    e.itr = v[6] > 0 ? v[9] / v[6] : 0.0;
    std::vector<EpisodeRow>& rows = out[e.humans];
    if (e.humans < 0 || e.index != static_cast<int>(rows.size())) {
      return absl::InvalidArgumentError(absl::StrCat(path, ":", table.line_numbers[r],
                                                     ": expected case ", rows.size(),
                                                     " of ", e.humans, " humans"));
    }
    rows.push_back(e);
  }
  return out;
}

std::string FormatSpread(Metric m, const Spread& s) {
  if (s.n == 0) return "-";
  const bool percent = MetricDisplay(m, 1.0) != 1.0;
  const char* format = percent ? "%.1f" : "%.2f";
  std::string out = absl::StrFormat(format, MetricDisplay(m, s.mean));
  if (s.n >= 2) {
    absl::StrAppend(&out, " ± ", absl::StrFormat(format, MetricDisplay(m, s.stddev)));
  }
  return out;
}

absl::StatusOr<Curves> ReadCurves(const std::string& path) {
  CROWDRL_ASSIGN_OR_RETURN(const std::string text, ReadFileToString(path));
  Curves curves;
  int line_no = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_no;
    if (absl::StripAsciiWhitespace(line).empty()) continue;
    std::vector<std::string> cells = absl::StrSplit(line, ',');
    if (curves.header.empty()) {
      curves.header = cells;
      for (const std::string& name : cells) curves.columns[name];
      continue;
    }
    if (cells.size() != curves.header.size()) {
      return absl::InvalidArgumentError(absl::StrCat(path, ":", line_no, ": expected ",
                                                     curves.header.size(), " columns, got ",
                                                     cells.size()));
    }
    for (size_t c = 0; c < cells.size(); ++c) {
      double v = std::nan("");  // empty: undefined (e.g. no episode ended in that update)
      if (!cells[c].empty() && !absl::SimpleAtod(cells[c], &v)) {
        return absl::InvalidArgumentError(absl::StrCat(path, ":", line_no, ": column ",
                                                       curves.header[c], " is not a number: \"",
                                                       cells[c], "\""));
      }
      curves.columns[curves.header[c]].push_back(v);
    }
    ++curves.rows;
  }
  if (curves.header.empty()) return absl::InvalidArgumentError(absl::StrCat(path, ": empty"));
  return curves;
}

std::string NewestCheckpoint(const std::string& run_dir) {
  std::string newest;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(run_dir + "/checkpoints", ec)) {
    const std::string name = e.path().filename().string();
    if (absl::StartsWith(name, "ckpt-") && absl::EndsWith(name, ".pt") &&
        (newest.empty() || e.path().string() > newest)) {
      newest = e.path().string();
    }
  }
  return newest;
}

std::string ResolvedCheckpoint::Describe() const {
  if (which == "best") {
    return selected_by == "validation" ? "best validation success rate"
                                       : "best moving-average training return";
  }
  if (which == "newest") return "newest; the run kept no best.pt";
  return "as given";
}

absl::StatusOr<ResolvedCheckpoint> ResolveCheckpoint(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec)) return ResolvedCheckpoint{path, "file", ""};
  if (!std::filesystem::is_directory(path, ec)) {
    return absl::NotFoundError(absl::StrCat("checkpoint ", path, " does not exist"));
  }
  const std::string best = path + "/checkpoints/best.pt";
  if (std::filesystem::is_regular_file(best, ec)) {
    std::string selected_by = "training_return";
    v1::BestCheckpointInfo info;
    if (ReadProtoJson(path + "/checkpoints/best.json", &info).ok() &&
        !info.selected_by().empty()) {
      selected_by = info.selected_by();
    }
    return ResolvedCheckpoint{best, "best", selected_by};
  }
  const std::string newest = NewestCheckpoint(path);
  if (!newest.empty()) return ResolvedCheckpoint{newest, "newest", ""};
  return absl::NotFoundError(absl::StrCat(
      path, " is a directory without checkpoints/best.pt or checkpoints/ckpt-*.pt"));
}

}  // namespace crowdrl::experiments
