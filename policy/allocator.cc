#include "policy/allocator.h"

#include <malloc.h>

#include <cstdlib>

namespace crowdrl::policy {

void TuneAllocatorForTorch() {
  mallopt(M_MMAP_THRESHOLD, 1 << 30);  // serve large blocks from the heap
  mallopt(M_TRIM_THRESHOLD, 1 << 30);  // do not give freed memory back at once
  mallopt(M_TOP_PAD, 64 << 20);        // grow the heap in 64 MiB steps
  // glibc gives every thread that allocates an arena of its own and keeps
  // what each freed; the learner's gRPC, update and validation threads each
  // held theirs: HostileTest.ClientsThatNeverReadCannotGrowTheLearner's
  // learner grew by 110-127 MB with an arena per thread, 47-60 MB with 2.
  // An explicit MALLOC_ARENA_MAX is left as it is.
  if (std::getenv("MALLOC_ARENA_MAX") == nullptr) mallopt(M_ARENA_MAX, 2);
}

}  // namespace crowdrl::policy
