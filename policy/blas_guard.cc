#include "policy/blas_guard.h"

#include <dlfcn.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <mutex>

namespace crowdrl::policy {
namespace {

std::mutex& BlasMutex() {
  static std::mutex* mu = new std::mutex;  // never destroyed: BLAS may run at exit
  return *mu;
}

std::atomic<int64_t> guarded_calls{0};

// The BLAS library's own `name` (the next definition after this binary's).
template <typename Fn>
Fn Next(const char* name) {
  void* f = dlsym(RTLD_NEXT, name);
  if (f == nullptr) {
    std::fprintf(stderr, "crowdrl: BLAS function %s not found (%s)\n", name, dlerror());
    std::abort();
  }
  return reinterpret_cast<Fn>(f);
}

// Calls the real `name` under the mutex.
#define CROWDRL_GUARDED_BLAS(name, ...)                                              \
  using Fn = decltype(&name);                                                        \
  static const Fn real = Next<Fn>(#name);                                            \
  guarded_calls.fetch_add(1, std::memory_order_relaxed);                             \
  std::lock_guard<std::mutex> lock(BlasMutex());                                     \
  real(__VA_ARGS__)

}  // namespace

int64_t GuardedBlasCalls() { return guarded_calls.load(std::memory_order_relaxed); }

}  // namespace crowdrl::policy

// The reference BLAS (Fortran) interface, as LibTorch declares it.
extern "C" {

void sgemm_(char* ta, char* tb, int* m, int* n, int* k, float* alpha, const float* a, int* lda,
            const float* b, int* ldb, float* beta, float* c, int* ldc);
void dgemm_(char* ta, char* tb, int* m, int* n, int* k, double* alpha, const double* a, int* lda,
            const double* b, int* ldb, double* beta, double* c, int* ldc);
void sgemv_(char* trans, int* m, int* n, float* alpha, const float* a, int* lda, const float* x,
            int* incx, float* beta, float* y, int* incy);
void dgemv_(char* trans, int* m, int* n, double* alpha, const double* a, int* lda,
            const double* x, int* incx, double* beta, double* y, int* incy);
void strsm_(char* side, char* uplo, char* trans, char* diag, int* m, int* n, float* alpha,
            const float* a, int* lda, float* b, int* ldb);
void dtrsm_(char* side, char* uplo, char* trans, char* diag, int* m, int* n, double* alpha,
            const double* a, int* lda, double* b, int* ldb);

void sgemm_(char* ta, char* tb, int* m, int* n, int* k, float* alpha, const float* a, int* lda,
            const float* b, int* ldb, float* beta, float* c, int* ldc) {
  using namespace crowdrl::policy;
  CROWDRL_GUARDED_BLAS(sgemm_, ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
}
void dgemm_(char* ta, char* tb, int* m, int* n, int* k, double* alpha, const double* a, int* lda,
            const double* b, int* ldb, double* beta, double* c, int* ldc) {
  using namespace crowdrl::policy;
  CROWDRL_GUARDED_BLAS(dgemm_, ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
}
void sgemv_(char* trans, int* m, int* n, float* alpha, const float* a, int* lda, const float* x,
            int* incx, float* beta, float* y, int* incy) {
  using namespace crowdrl::policy;
  CROWDRL_GUARDED_BLAS(sgemv_, trans, m, n, alpha, a, lda, x, incx, beta, y, incy);
}
void dgemv_(char* trans, int* m, int* n, double* alpha, const double* a, int* lda,
            const double* x, int* incx, double* beta, double* y, int* incy) {
  using namespace crowdrl::policy;
  CROWDRL_GUARDED_BLAS(dgemv_, trans, m, n, alpha, a, lda, x, incx, beta, y, incy);
}
void strsm_(char* side, char* uplo, char* trans, char* diag, int* m, int* n, float* alpha,
            const float* a, int* lda, float* b, int* ldb) {
  using namespace crowdrl::policy;
  CROWDRL_GUARDED_BLAS(strsm_, side, uplo, trans, diag, m, n, alpha, a, lda, b, ldb);
}
void dtrsm_(char* side, char* uplo, char* trans, char* diag, int* m, int* n, double* alpha,
            const double* a, int* lda, double* b, int* ldb) {
  using namespace crowdrl::policy;
  CROWDRL_GUARDED_BLAS(dtrsm_, side, uplo, trans, diag, m, n, alpha, a, lda, b, ldb);
}

}  // extern "C"
