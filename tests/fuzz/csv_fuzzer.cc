// Untrusted text as the ORCA agents CSV of `crowdrl sim orca`: the strict
// numeric reader must return rows or an error naming the line, never crash.
#include <string>
#include <vector>

#include "common/csv.h"
#include "tests/fuzz/fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::vector<std::string> kHeader = {"case", "neighbor_dist", "px", "py", "vx",
                                                   "vy",   "radius",        "v_pref", "gx", "gy"};
  const absl::string_view text(reinterpret_cast<const char*>(data), size);
  const auto table = crowdrl::ParseNumericCsv(text, "<fuzz>", kHeader);
  if (table.ok()) {
    for (const std::vector<double>& row : table->rows) {
      if (row.size() != kHeader.size()) __builtin_trap();
    }
    if (table->rows.size() != table->line_numbers.size()) __builtin_trap();
  }
  return 0;
}
