// Reading what a run directory holds (curves.csv, summary.json, actor
// summaries) in the integration tests.
#ifndef CROWDRL_TESTS_INTEGRATION_RUN_FILES_H_
#define CROWDRL_TESTS_INTEGRATION_RUN_FILES_H_

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"
#include "google/protobuf/struct.pb.h"
#include "tests/test_util.h"

namespace crowdrl::testing {

// The rows of a CSV file with a header as column -> value (empty cells are
// absent); empty when the file does not exist.
inline std::vector<std::map<std::string, double>> ReadCsv(const std::string& path) {
  std::vector<std::map<std::string, double>> rows;
  if (!std::filesystem::exists(path)) return rows;
  const std::string text = ReadFileOrDie(path);
  std::vector<std::string> header;
  for (absl::string_view line : absl::StrSplit(text, '\n', absl::SkipEmpty())) {
    const std::vector<std::string> cells = absl::StrSplit(line, ',');
    if (header.empty()) {
      header = cells;
      continue;
    }
    std::map<std::string, double> row;
    for (size_t i = 0; i < cells.size() && i < header.size(); ++i) {
      double v = 0;
      if (absl::SimpleAtod(cells[i], &v)) row[header[i]] = v;
    }
    rows.push_back(row);
  }
  return rows;
}

// A run directory's curves.csv.
inline std::vector<std::map<std::string, double>> ReadCurves(const std::string& run_dir) {
  return ReadCsv(run_dir + "/curves.csv");
}

inline google::protobuf::Value ReadJson(const std::string& path) {
  return ParseJsonOrDie(ReadFileOrDie(path));
}

// The actor summaries <run_dir>/actors/*.json.
inline std::vector<google::protobuf::Value> ActorSummaries(const std::string& dir) {
  std::vector<google::protobuf::Value> out;
  if (!std::filesystem::exists(dir)) return out;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() == ".json") out.push_back(ReadJson(entry.path().string()));
  }
  return out;
}

// A number; also one written as a string, as proto3 JSON writes 64-bit
// integers (summary.json's counters).
inline double Num(const google::protobuf::Value& v, const std::string& key) {
  const google::protobuf::Value& f = Field(v, key);
  double parsed = 0;
  if (f.has_string_value() && absl::SimpleAtod(f.string_value(), &parsed)) return parsed;
  return f.number_value();
}

}  // namespace crowdrl::testing

#endif  // CROWDRL_TESTS_INTEGRATION_RUN_FILES_H_
