// Makes LibTorch's level-2/3 BLAS calls safe from several threads at once.
//
// Debian's libopenblas0-serial (0.3.21, built SINGLE_THREADED without
// USE_LOCKING) hands out its GEMM work buffers from an unlocked table, so two
// threads multiplying at once can share a buffer and get wrong products: a
// plain C program calling sgemm_ from two threads got 0-309 wrong 96 x 96
// products in 40,000 on this project's machines, and
// tests/policy/blas_guard_test.cc, run with the calls unguarded, failed in 2
// of 3 runs. crowdrl's multi-threaded PPO update (ppo.update_threads > 1) and
// parallel evaluation call LibTorch from several threads, so every binary
// that links crowdrl_policy defines sgemv_, strsm_, their double versions and
// dgemm_ itself, and sgemm_ in policy/matmul.cc (which sends a product here
// when it does not go to oneDNN); the dynamic linker binds LibTorch's calls
// to these.
// Each call runs in a copy of the BLAS library that no other thread is using
// at that moment: the process's own (found with dlsym RTLD_NEXT) or, when
// that one is busy, a second, third or fourth copy of the same file loaded
// with dlmopen into its own link-map namespace, with its own buffers. The
// copies run the same code, so a product has the same bits whichever copy
// computes it; concurrent products run in parallel. If no copy can be loaded
// (or in sanitizer builds) the calls take turns on the one library. Level-1
// calls (dot, axpy, scal, copy) use no shared buffers and pass straight
// through.
#ifndef CROWDRL_POLICY_BLAS_GUARD_H_
#define CROWDRL_POLICY_BLAS_GUARD_H_

#include <cstdint>

namespace crowdrl::policy {

// Level-2/3 BLAS calls that went through the guard in this process so far;
// grows with every LibTorch matrix product when the guard is in effect (a
// binary that does not export the wrappers would leave it at 0).
int64_t GuardedBlasCalls();

// Copies of the BLAS library in use so far: 1 after the first call, more once
// calls have overlapped (at most 4).
int LoadedBlasCopies();

// The process's own sgemm_ (OpenBLAS), run in a copy no other thread is using
// at the moment. The sgemm_ that LibTorch's calls bind to is policy/matmul.cc's,
// which sends the products that do not go to oneDNN here.
void GuardedSgemm(char* ta, char* tb, int* m, int* n, int* k, float* alpha, const float* a,
                  int* lda, const float* b, int* ldb, float* beta, float* c, int* ldc);

}  // namespace crowdrl::policy

#endif  // CROWDRL_POLICY_BLAS_GUARD_H_
