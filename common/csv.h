// A strict reader for small numeric CSV files (header + rows), used by
// `crowdrl sim orca`. Errors name the source, line and column.
#ifndef CROWDRL_COMMON_CSV_H_
#define CROWDRL_COMMON_CSV_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace crowdrl {

struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  std::vector<int> line_numbers;  // 1-based source line of each row
};

// Parses `text`: the first non-empty line is the header and must equal
// `expected_header` (column names, in order); every other non-empty line must
// have that many finite numbers. `source` names the input in errors.
absl::StatusOr<CsvTable> ParseNumericCsv(
    absl::string_view text, absl::string_view source,
    const std::vector<std::string>& expected_header);

absl::StatusOr<CsvTable> ReadNumericCsvFile(
    const std::string& path, const std::vector<std::string>& expected_header);

}  // namespace crowdrl

#endif  // CROWDRL_COMMON_CSV_H_
