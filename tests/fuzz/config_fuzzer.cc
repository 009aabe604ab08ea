// Untrusted text as a run config: the text-format parser, the `--set`
// override parser (the first line of the input) and the validator must
// return a status for anything, never crash.
#include <string>

#include "config/config.h"
#include "crowdrl/v1/config.pb.h"
#include "tests/fuzz/fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  crowdrl::v1::RunConfig config;
  if (crowdrl::MergeConfigText(text, "<fuzz>", &config).ok()) {
    (void)crowdrl::ValidateRunConfig(config);
    (void)crowdrl::ConfigToText(config);
  }
  const std::string first_line = text.substr(0, text.find('\n'));
  (void)crowdrl::OverrideRunConfig(crowdrl::v1::RunConfig(), {first_line});
  return 0;
}
