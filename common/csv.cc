#include "common/csv.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"

namespace crowdrl {

absl::StatusOr<CsvTable> ParseNumericCsv(
    absl::string_view text, absl::string_view source,
    const std::vector<std::string>& expected_header) {
  CsvTable table;
  int line_no = 0;
  bool have_header = false;
  for (absl::string_view raw : absl::StrSplit(text, '\n')) {
    ++line_no;
    const absl::string_view line = absl::StripAsciiWhitespace(raw);
    if (line.empty()) continue;
    std::vector<std::string> cells;
    for (absl::string_view cell : absl::StrSplit(line, ',')) {
      cells.emplace_back(absl::StripAsciiWhitespace(cell));
    }
    if (!have_header) {
      if (cells != expected_header) {
        return absl::InvalidArgumentError(absl::StrCat(
            source, ":", line_no, ": header must be \"",
            absl::StrJoin(expected_header, ","), "\", got \"", line, "\""));
      }
      table.header = std::move(cells);
      have_header = true;
      continue;
    }
    if (cells.size() != expected_header.size()) {
      return absl::InvalidArgumentError(
          absl::StrCat(source, ":", line_no, ": expected ",
                       expected_header.size(), " columns, got ", cells.size()));
    }
    std::vector<double> row(cells.size());
    for (size_t c = 0; c < cells.size(); ++c) {
      if (!absl::SimpleAtod(cells[c], &row[c]) || !std::isfinite(row[c])) {
        return absl::InvalidArgumentError(absl::StrCat(
            source, ":", line_no, ": column ", expected_header[c],
            " must be a finite number, got \"", cells[c], "\""));
      }
    }
    table.rows.push_back(std::move(row));
    table.line_numbers.push_back(line_no);
  }
  if (!have_header) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": empty file (expected header \"",
                     absl::StrJoin(expected_header, ","), "\")"));
  }
  return table;
}

absl::StatusOr<CsvTable> ReadNumericCsvFile(
    const std::string& path, const std::vector<std::string>& expected_header) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open ", path));
  std::stringstream buffer;
  buffer << in.rdbuf();
  return ParseNumericCsv(buffer.str(), path, expected_header);
}

}  // namespace crowdrl
