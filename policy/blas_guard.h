// Serialises LibTorch's level-2/3 BLAS calls across the threads of a process.
//
// Debian's libopenblas0-serial (0.3.21, built SINGLE_THREADED without
// USE_LOCKING) hands out its GEMM work buffers from an unlocked table, so two
// threads multiplying at once can share a buffer and get wrong products: a
// plain C program calling sgemm_ from two threads got 0-309 wrong 96 x 96
// products in 40,000 on this project's machines, and
// tests/policy/blas_guard_test.cc, run with the lock taken out, failed in 2
// of 3 runs. crowdrl's multi-threaded PPO update
// (ppo.update_threads > 1) and parallel evaluation call LibTorch from several
// threads, so every binary that links crowdrl_policy defines sgemm_, sgemv_,
// strsm_ and their double versions itself: the dynamic linker binds
// LibTorch's calls to these definitions, which take one process-wide mutex
// and call the BLAS library's own function (dlsym RTLD_NEXT). Level-1 calls
// (dot, axpy, scal, copy) use no shared buffers and pass straight through.
#ifndef CROWDRL_POLICY_BLAS_GUARD_H_
#define CROWDRL_POLICY_BLAS_GUARD_H_

#include <cstdint>

namespace crowdrl::policy {

// Level-2/3 BLAS calls that went through the guard in this process so far;
// grows with every LibTorch matrix product when the guard is in effect (a
// binary that does not export the wrappers would leave it at 0).
int64_t GuardedBlasCalls();

}  // namespace crowdrl::policy

#endif  // CROWDRL_POLICY_BLAS_GUARD_H_
