#include "env/seeds.h"

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace crowdrl::env {

absl::StatusOr<std::vector<uint32_t>> EvaluationSeeds(absl::string_view protocol,
                                                      int cases, uint32_t first_seed) {
  if (cases < 1 || cases > kMaxTestCases) {
    return absl::InvalidArgumentError(absl::StrCat(
        "eval.cases must be in [1, ", kMaxTestCases, "], got ", cases));
  }
  std::vector<uint32_t> seeds;
  seeds.reserve(cases);
  if (protocol == "crowdrl") {
    for (int k = 0; k < cases; ++k) seeds.push_back(first_seed + k);
  } else if (protocol == "crowdnav") {
    for (int e = 0; e < cases; ++e) seeds.push_back(first_seed + 2 * (e / 2));
  } else {
    return absl::InvalidArgumentError(absl::StrCat(
        "eval.protocol must be one of crowdrl, crowdnav, got \"", protocol, "\""));
  }
  return seeds;
}

}  // namespace crowdrl::env
