// The current UTC time formatted with strftime, for file names and stamps.
#ifndef CROWDRL_COMMON_UTC_TIME_H_
#define CROWDRL_COMMON_UTC_TIME_H_

#include <ctime>
#include <string>

namespace crowdrl {

// E.g. UtcNow("%Y-%m-%dT%H:%M:%SZ") -> "2026-12-13T15:30:09Z".
inline std::string UtcNow(const char* strftime_format) {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[128];
  const size_t n = std::strftime(buf, sizeof(buf), strftime_format, &tm);
  return std::string(buf, n);
}

}  // namespace crowdrl

#endif  // CROWDRL_COMMON_UTC_TIME_H_
