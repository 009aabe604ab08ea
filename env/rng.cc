#include "env/rng.h"

#include "env/check.h"

namespace crowdrl::env {

int64_t NumpyRandom::RandInt(int64_t lo, int64_t hi) {
  CROWDRL_CHECK(hi > lo, "RandInt needs hi > lo");
  const uint64_t range = static_cast<uint64_t>(hi - lo) - 1;
  if (range == 0) return lo;
  // Smallest 2^k - 1 covering range.
  uint64_t mask = range;
  mask |= mask >> 1;
  mask |= mask >> 2;
  mask |= mask >> 4;
  mask |= mask >> 8;
  mask |= mask >> 16;
  mask |= mask >> 32;
  if (range <= 0xFFFFFFFFULL) {
    if (range == 0xFFFFFFFFULL) return lo + NextUint32();
    uint64_t value;
    do {
      value = NextUint32() & mask;
    } while (value > range);
    return lo + static_cast<int64_t>(value);
  }
  // numpy's next_uint64 for MT19937: high word first.
  uint64_t value;
  do {
    const uint64_t high = NextUint32();
    value = ((high << 32) | NextUint32()) & mask;
  } while (value > range);
  return lo + static_cast<int64_t>(value);
}

}  // namespace crowdrl::env
