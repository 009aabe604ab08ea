// glibc malloc returns every large block (>= 128 KiB by default) to the
// kernel on free and maps it again on the next allocation, so LibTorch's
// per-op temporaries page-fault on every PPO minibatch. Raising the mmap and
// trim thresholds keeps that memory in the heap: in one measurement a `lite`
// forward+backward on 8 envs x 30 steps went from 69 ms to 27 ms
// (docs/policy.md). Call once at program start, before any tensor exists.
#ifndef CROWDRL_POLICY_ALLOCATOR_H_
#define CROWDRL_POLICY_ALLOCATOR_H_

namespace crowdrl::policy {

void TuneAllocatorForTorch();

}  // namespace crowdrl::policy

#endif  // CROWDRL_POLICY_ALLOCATOR_H_
