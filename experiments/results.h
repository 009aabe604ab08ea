// Reading the result files of runs (eval.json, summary.json, curves.csv;
// the JSON ones' schema is proto/crowdrl/v1/results.proto) and
// aggregating evaluation metrics over seeds: the data layer under
// `crowdrl grid` and `crowdrl report`.
#ifndef CROWDRL_EXPERIMENTS_RESULTS_H_
#define CROWDRL_EXPERIMENTS_RESULTS_H_

#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "crowdrl/v1/results.pb.h"
#include "env/evaluate.h"

namespace crowdrl::experiments {

// The metrics of one evaluation at one human count, as in eval.json. Rates
// and ITR in [0, 1]; NaN where undefined (NT/PL without successes, SD
// without intrusions).
enum Metric { kSr, kCollision, kTimeout, kNt, kPl, kItr, kSd, kReturn, kNumMetrics };
struct EvalRow {
  int humans = 0;
  double density_per_m2 = 0.0;
  int episodes = 0;
  std::array<double, kNumMetrics> m{};
};
struct EvalFile {
  std::string robot_policy;
  std::string protocol;
  int cases = 0;
  std::vector<EvalRow> rows;  // one per human count, in file order
};
absl::StatusOr<EvalFile> ReadEvalFile(const std::string& path);
// The metrics of one human count into an eval.json row (crowdrl eval's
// writer); undefined (NaN) values stay absent.
void SetEvalMetrics(const env::EvalMetrics& m, v1::EvalRow* row);

// The column key in eval.json, and a short label ("SR", "NT (s)", ...).
const char* MetricJsonKey(Metric m);
const char* MetricLabel(Metric m);
// The paper's display: rates and ITR as %, others as is.
double MetricDisplay(Metric m, double value);

// Mean and spread of a metric over seeds; values that are NaN (undefined)
// are left out, n counts the defined ones.
struct Spread {
  int n = 0;
  double mean = std::nan("");
  double stddev = std::nan("");  // sample standard deviation (n - 1); NaN for n < 2
  double min = std::nan("");
  double max = std::nan("");
};
Spread SpreadOf(const std::vector<double>& values);

// A difference of means between two sets of seeds (a - b) with its 95 %
// confidence interval by Welch's t (unequal variances; the degrees of
// freedom rounded down, which widens the interval). NaN values are left out;
// lo/hi are NaN unless both sides have at least 2 values.
struct Difference {
  int n_a = 0, n_b = 0;
  double mean = std::nan("");
  double lo = std::nan(""), hi = std::nan("");
};
Difference WelchDifference(const std::vector<double>& a, const std::vector<double>& b);
// A paired bootstrap of mean(a) - mean(b) over cases (a[i] and b[i] are
// the same test case under two policies): `resamples` draws of the case
// indices with replacement (a fixed-seed generator: the same inputs give the
// same interval), the 2.5 and 97.5 percentiles of the resampled difference.
// n_a = n_b = cases; INVALID_ARGUMENT when the sizes differ or are 0.
absl::StatusOr<Difference> PairedBootstrap(const std::vector<double>& a,
                                           const std::vector<double>& b, int resamples = 10000);

// Per-episode results of an evaluation (`crowdrl eval --episodes_out`),
// what a paired comparison over the same test cases needs. One CSV row per
// episode, kEpisodesCsvHeader's columns, in case order per human count.
inline constexpr char kEpisodesCsvHeader[] =
    "humans,case,seed,success,collision,timeout,steps,nav_time_s,path_length_m,"
    "intrusion_steps,return";
std::string EpisodesCsvRows(int humans, const std::vector<env::EpisodeSummary>& episodes);
struct EpisodeRow {
  int humans = 0;
  int index = 0;  // the case: 0 .. cases - 1
  uint32_t seed = 0;
  bool success = false, collision = false;
  double itr = 0.0;  // intrusion steps / steps, in [0, 1]
};
// Human count -> its episodes in case order.
absl::StatusOr<std::map<int, std::vector<EpisodeRow>>> ReadEpisodesCsv(const std::string& path);

// The two-sided 95 % quantile of Student's t with `df` degrees of freedom
// (df >= 1; 1.96 from 1000 on).
double StudentT975(int df);

// "84.0 ± 3.1" (display units, one decimal for %, two otherwise), "84.0" for
// one value, "-" for none.
std::string FormatSpread(Metric m, const Spread& s);

// curves.csv of a run: the columns by name.
struct Curves {
  std::vector<std::string> header;
  std::map<std::string, std::vector<double>> columns;
  size_t rows = 0;
};
absl::StatusOr<Curves> ReadCurves(const std::string& path);

// The newest checkpoint of a run directory (<run_dir>/checkpoints/ckpt-<9
// digit updates>.pt, the learner's naming), "" when there is none.
std::string NewestCheckpoint(const std::string& run_dir);

// The checkpoint to evaluate for `path`: a file is itself ("file"); a
// directory (a run directory, a grid cell, a shipped model under models/) is
// its checkpoints/best.pt when the learner kept one ("best": the highest
// validation success rate with checkpoint.validate_every_updates, else the
// highest moving-average training return, checkpoint.best_window), else its
// newest checkpoint ("newest"). NOT_FOUND naming the path when there is
// neither.
struct ResolvedCheckpoint {
  std::string path;
  std::string which;  // "file" | "best" | "newest"
  // For "best": best.json's selected_by, "validation" or "training_return"
  // (runs from before validation wrote no selected_by: "training_return").
  std::string selected_by;
  // A sentence for logs: which checkpoint this is and why.
  std::string Describe() const;
};
absl::StatusOr<ResolvedCheckpoint> ResolveCheckpoint(const std::string& path);

}  // namespace crowdrl::experiments

#endif  // CROWDRL_EXPERIMENTS_RESULTS_H_
