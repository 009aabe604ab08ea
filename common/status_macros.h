// Status helpers missing from abseil 20220623.
#ifndef CROWDRL_COMMON_STATUS_MACROS_H_
#define CROWDRL_COMMON_STATUS_MACROS_H_

#include "absl/status/status.h"

#define CROWDRL_RETURN_IF_ERROR(expr)          \
  do {                                         \
    const absl::Status crowdrl_status_ = (expr); \
    if (!crowdrl_status_.ok()) return crowdrl_status_; \
  } while (false)

#define CROWDRL_CONCAT_INNER_(a, b) a##b
#define CROWDRL_CONCAT_(a, b) CROWDRL_CONCAT_INNER_(a, b)

// CROWDRL_ASSIGN_OR_RETURN(auto x, MakeX()) returns the error status or
// binds the value.
#define CROWDRL_ASSIGN_OR_RETURN(lhs, expr) \
  CROWDRL_ASSIGN_OR_RETURN_IMPL_(CROWDRL_CONCAT_(crowdrl_or_, __LINE__), lhs, expr)
#define CROWDRL_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                                   \
  if (!tmp.ok()) return tmp.status();                  \
  lhs = std::move(tmp).value()

#endif  // CROWDRL_COMMON_STATUS_MACROS_H_
