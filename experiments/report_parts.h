// The pieces the sections of `crowdrl report` share (report.cc: runs,
// Tables 1-2, curves, episodes; report_grid.cc: grids and Table 3): the
// document writer (Markdown with SVG files beside it, or one HTML page),
// tables, the paper's number format and curve smoothing. Internal to the
// report; not a public API.
#ifndef CROWDRL_EXPERIMENTS_REPORT_PARTS_H_
#define CROWDRL_EXPERIMENTS_REPORT_PARTS_H_

#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "experiments/paper_tables.h"
#include "experiments/report.h"
#include "experiments/results.h"
#include "experiments/svg.h"

namespace crowdrl::experiments {

inline constexpr Metric kPaperMetrics[] = {kSr, kNt, kPl, kItr, kSd};
inline constexpr int kSmoothUpdates = 25;
inline constexpr size_t kMaxPlotPoints = 400;

struct Table {
  std::string caption;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};

// As the paper prints them: SR with one decimal, everything else with two.
std::string PaperValue(double v, Metric m);
double PaperMetric(const PaperRow& r, Metric m);

// A moving average over `window` points (shorter at the start).
std::vector<double> Smooth(const std::vector<double>& v, int window);
// Keeps at most `max_points` evenly spaced points (and the last one).
void Thin(Series* s, size_t max_points);
// Lower-case letters and digits, everything else '_' (file names).
std::string SafeName(const std::string& s);

// The report document: headings, paragraphs, tables and figures in order.
// Markdown into a file that holds kReportBegin and kReportEnd lines replaces
// only what stands between them (embedded(): a generated section of a
// hand-written page). With options.check nothing is written: Finish compares
// what it would write with the files there.
inline constexpr char kReportBegin[] = "<!-- crowdrl report: begin -->";
inline constexpr char kReportEnd[] = "<!-- crowdrl report: end -->";
class Writer {
 public:
  explicit Writer(const ReportOptions& o);
  bool embedded() const { return !before_.empty(); }
  void Heading(int level, const std::string& text);
  void Paragraph(const std::string& text);
  void Emit(const Table& t);
  // A link to `path` (a file or directory, relative to the working
  // directory) as the document's reader follows it: Markdown links are
  // relative to the document; HTML shows the path.
  std::string Link(const std::string& path) const;
  // Embeds (HTML) or writes and links (Markdown) one SVG picture.
  absl::Status Figure(const std::string& name, const std::string& svg, const std::string& alt);
  // Writes the document and its figures; returns every path written, the
  // document first. With options.check: FAILED_PRECONDITION naming each file
  // whose content differs (or is missing), nothing written.
  absl::StatusOr<std::vector<std::string>> Finish();

 private:
  const ReportOptions& o_;
  std::string files_dir_, files_rel_;
  std::string doc_;
  std::string before_, after_;  // the page around the markers (embedded)
  std::vector<std::pair<std::string, std::string>> figures_;  // path, content
};

// The reference curve's (--reference) `column` as a plot series named
// `name`, smoothed like the runs' curves (its rows are 20 updates apart);
// points beyond max_env_steps are left out. Nothing without a reference, the
// column, or a point in range.
std::optional<Series> ReferenceSeries(
    const std::optional<Curves>& reference, const std::string& column, const std::string& name,
    double max_env_steps = std::numeric_limits<double>::infinity());

// Table 3 (or a generic grid table), the cells' training curves (return, with
// the reference beside it, and success rate) and the heatmaps of one
// `crowdrl grid` directory (report_grid.cc).
absl::Status GridSection(Writer& w, const std::string& dir, const std::optional<Curves>& reference,
                         const std::string& reference_name);

}  // namespace crowdrl::experiments

#endif  // CROWDRL_EXPERIMENTS_REPORT_PARTS_H_
