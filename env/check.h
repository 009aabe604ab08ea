// Precondition checks for env/ (abseil 20220623 has no absl/log). CHECK is
// always on; DCHECK only in debug builds, for hot paths such as Step and ORCA.
#ifndef CROWDRL_ENV_CHECK_H_
#define CROWDRL_ENV_CHECK_H_

#include <cstdio>
#include <cstdlib>

#define CROWDRL_CHECK(cond, msg)                                          \
  do {                                                                     \
    if (!(cond)) {                                                         \
      std::fprintf(stderr, "%s:%d: check failed: %s: %s\n", __FILE__,      \
                   __LINE__, #cond, msg);                                  \
      std::abort();                                                        \
    }                                                                      \
  } while (false)

#ifdef NDEBUG
#define CROWDRL_DCHECK(cond, msg) \
  do {                            \
  } while (false && (cond))
#else
#define CROWDRL_DCHECK(cond, msg) CROWDRL_CHECK(cond, msg)
#endif

#endif  // CROWDRL_ENV_CHECK_H_
