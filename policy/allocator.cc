#include "policy/allocator.h"

#include <malloc.h>

namespace crowdrl::policy {

void TuneAllocatorForTorch() {
  mallopt(M_MMAP_THRESHOLD, 1 << 30);  // serve large blocks from the heap
  mallopt(M_TRIM_THRESHOLD, 1 << 30);  // do not give freed memory back at once
  mallopt(M_TOP_PAD, 64 << 20);        // grow the heap in 64 MiB steps
}

}  // namespace crowdrl::policy
