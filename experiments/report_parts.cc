#include "experiments/report_parts.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>

#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "common/files.h"
#include "common/status_macros.h"

namespace crowdrl::experiments {
namespace {

namespace fs = std::filesystem;

std::string StripProlog(const std::string& svg) {
  const size_t pos = svg.find("<svg");
  return pos == std::string::npos ? svg : svg.substr(pos);
}

std::string HtmlEscapeText(const std::string& s) { return XmlEscape(s); }

}  // namespace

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

std::string SafeName(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) ? static_cast<char>(std::tolower(c)) : '_';
  return out;
}

Writer::Writer(const ReportOptions& o) : o_(o) {
  const fs::path out(o.out_path);
  files_dir_ = (out.parent_path() / (out.stem().string() + "_files")).string();
  files_rel_ = out.stem().string() + "_files";
  if (o.html || !fs::exists(out)) return;
  absl::StatusOr<std::string> page = ReadFileToString(o.out_path);
  if (!page.ok()) return;
  const size_t begin = page->find(kReportBegin);
  const size_t end = begin == std::string::npos ? begin : page->find(kReportEnd, begin);
  if (end == std::string::npos) return;
  before_ = page->substr(0, begin + std::string(kReportBegin).size()) + "\n\n";
  after_ = page->substr(end);
}

std::string Writer::Link(const std::string& path) const {
  if (o_.html) return path;
  const fs::path doc_dir = fs::absolute(fs::path(o_.out_path)).parent_path();
  const std::string rel = fs::absolute(fs::path(path))
                              .lexically_normal()
                              .lexically_relative(doc_dir.lexically_normal())
                              .string();
  return absl::StrCat("[", path, "](", rel.empty() ? path : rel, ")");
}

void Writer::Heading(int level, const std::string& text) {
  if (o_.html) {
    absl::StrAppend(&doc_, "<h", level, ">", HtmlEscapeText(text), "</h", level, ">\n");
  } else {
    absl::StrAppend(&doc_, std::string(level, '#'), " ", text, "\n\n");
  }
}

void Writer::Paragraph(const std::string& text) {
  if (o_.html) {
    absl::StrAppend(&doc_, "<p>", HtmlEscapeText(text), "</p>\n");
  } else {
    absl::StrAppend(&doc_, text, "\n\n");
  }
}

void Writer::Emit(const Table& t) {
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

absl::Status Writer::Figure(const std::string& name, const std::string& svg,
                          const std::string& alt) {
  if (o_.html) {
    absl::StrAppend(&doc_, "<figure>", StripProlog(svg), "<figcaption>", HtmlEscapeText(alt),
                    "</figcaption></figure>\n");
    return absl::OkStatus();
  }
  figures_.emplace_back(files_dir_ + "/" + name + ".svg", svg);
  absl::StrAppend(&doc_, "![", alt, "](", files_rel_, "/", name, ".svg)\n\n");
  return absl::OkStatus();
}

absl::StatusOr<std::vector<std::string>> Writer::Finish() {
  std::string text = doc_;
  if (o_.html) {
    text = absl::StrCat(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>crowdrl report</title>\n"
        "<style>body{font-family:sans-serif;max-width:1300px;margin:2em auto;padding:0 1em}"
        "table{border-collapse:collapse;margin:0.5em 0 1.5em}td,th{border:1px solid #ccc;"
        "padding:3px 8px;text-align:right}th{background:#f2f2f2}figure{margin:1em 0}"
        "</style></head><body>\n",
        doc_, "</body></html>\n");
  } else if (embedded()) {
    text = absl::StrCat(before_, doc_, after_);
  }
  std::vector<std::pair<std::string, std::string>> files = {{o_.out_path, text}};
  files.insert(files.end(), figures_.begin(), figures_.end());
  std::vector<std::string> paths;
  if (o_.check) {
    std::vector<std::string> stale;
    for (const auto& [path, content] : files) {
      absl::StatusOr<std::string> now = ReadFileToString(path);
      if (!now.ok() || *now != content) stale.push_back(path);
    }
    if (!stale.empty()) {
      return absl::FailedPreconditionError(absl::StrCat(
          "not what `crowdrl report` makes of these runs now: ", absl::StrJoin(stale, ", "),
          " (run the same command without --check to regenerate)"));
    }
  } else {
    if (!figures_.empty()) CROWDRL_RETURN_IF_ERROR(MakeDirectories(files_dir_));
    for (const auto& [path, content] : files) {
      CROWDRL_RETURN_IF_ERROR(WriteFileAtomically(path, content));
    }
  }
  for (const auto& f : files) paths.push_back(f.first);
  return paths;
}

}  // namespace crowdrl::experiments
