#include "policy/blas_guard.h"

#include <dlfcn.h>

#include <array>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <mutex>

namespace crowdrl::policy {
namespace {

// The reference BLAS (Fortran) interface, as LibTorch declares it.
using Sgemm = void (*)(char*, char*, int*, int*, int*, float*, const float*, int*, const float*,
                       int*, float*, float*, int*);
using Dgemm = void (*)(char*, char*, int*, int*, int*, double*, const double*, int*,
                       const double*, int*, double*, double*, int*);
using Sgemv = void (*)(char*, int*, int*, float*, const float*, int*, const float*, int*, float*,
                       float*, int*);
using Dgemv = void (*)(char*, int*, int*, double*, const double*, int*, const double*, int*,
                       double*, double*, int*);
using Strsm = void (*)(char*, char*, char*, char*, int*, int*, float*, const float*, int*, float*,
                       int*);
using Dtrsm = void (*)(char*, char*, char*, char*, int*, int*, double*, const double*, int*,
                       double*, int*);

struct Functions {
  Sgemm sgemm = nullptr;
  Dgemm dgemm = nullptr;
  Sgemv sgemv = nullptr;
  Dgemv dgemv = nullptr;
  Strsm strsm = nullptr;
  Dtrsm dtrsm = nullptr;
};

// Resolves every function in `handle` (RTLD_NEXT: the library this binary's
// wrappers hide). False when one is missing.
bool Resolve(void* handle, Functions& f) {
  f.sgemm = reinterpret_cast<Sgemm>(dlsym(handle, "sgemm_"));
  f.dgemm = reinterpret_cast<Dgemm>(dlsym(handle, "dgemm_"));
  f.sgemv = reinterpret_cast<Sgemv>(dlsym(handle, "sgemv_"));
  f.dgemv = reinterpret_cast<Dgemv>(dlsym(handle, "dgemv_"));
  f.strsm = reinterpret_cast<Strsm>(dlsym(handle, "strsm_"));
  f.dtrsm = reinterpret_cast<Dtrsm>(dlsym(handle, "dtrsm_"));
  return f.sgemm && f.dgemm && f.sgemv && f.dgemv && f.strsm && f.dtrsm;
}

// One copy of the BLAS library with its own globals (work buffers), used by
// one thread at a time. Copy 0 is the library the process loaded; copies 1..
// are loaded with dlmopen into new link-map namespaces the first time every
// lower copy is busy. glibc reserves static TLS for 4 namespaces by default
// (tunable glibc.rtld.nns), hence at most 3 extra copies. Sanitizer runtimes
// do not follow calls into other namespaces, so those builds keep one copy.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr int kMaxCopies = 1;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
constexpr int kMaxCopies = 1;
#else
constexpr int kMaxCopies = 4;
#endif
#else
constexpr int kMaxCopies = 4;
#endif

struct Copy {
  std::mutex mu;
  std::once_flag load_once;
  std::atomic<bool> usable{false};
  Functions fns;
};

std::array<Copy, kMaxCopies>& Copies() {
  static auto* copies = new std::array<Copy, kMaxCopies>;  // never destroyed: BLAS may run at exit
  return *copies;
}

std::atomic<int64_t> guarded_calls{0};
std::atomic<int> loaded_copies{0};

void Load(int index, Copy& c) {
  if (index == 0) {
    if (!Resolve(RTLD_NEXT, c.fns)) {
      std::fprintf(stderr, "crowdrl: the BLAS library's functions were not found (%s)\n",
                   dlerror());
      std::abort();
    }
  } else {
    // The file that defines copy 0's sgemm_, loaded once more on its own.
    Dl_info info;
    if (dladdr(reinterpret_cast<void*>(Copies()[0].fns.sgemm), &info) == 0 ||
        info.dli_fname == nullptr) {
      return;
    }
    void* handle = dlmopen(LM_ID_NEWLM, info.dli_fname, RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr || !Resolve(handle, c.fns)) {
      // Not an error: the calls wait for a loaded copy instead.
      static std::once_flag warned;
      std::call_once(warned, [&] {
        std::fprintf(stderr,
                     "crowdrl: note: a second copy of %s could not be loaded (%s); "
                     "concurrent matrix products will take turns\n",
                     info.dli_fname, dlerror());
      });
      return;
    }
  }
  loaded_copies.fetch_add(1, std::memory_order_relaxed);
  c.usable.store(true, std::memory_order_release);
}

bool Usable(int index) {
  Copy& c = Copies()[index];
  std::call_once(c.load_once, [&] { Load(index, c); });
  return c.usable.load(std::memory_order_acquire);
}

// Calls `fn` of a copy no other thread is using: the one this thread used
// last if it is free, else the first free one (loading it if needed); when
// all are busy, waits for copy 0.
template <typename Fn, typename... Args>
void Call(Fn Functions::*fn, Args... args) {
  guarded_calls.fetch_add(1, std::memory_order_relaxed);
  thread_local int last = 0;
  for (int k = 0; k < kMaxCopies; ++k) {
    const int i = k == 0 ? last : (k <= last ? k - 1 : k);
    if (!Usable(i)) continue;
    Copy& c = Copies()[i];
    std::unique_lock<std::mutex> lock(c.mu, std::try_to_lock);
    if (!lock.owns_lock()) continue;
    last = i;
    (c.fns.*fn)(args...);
    return;
  }
  Usable(0);
  Copy& c = Copies()[0];
  std::lock_guard<std::mutex> lock(c.mu);
  (c.fns.*fn)(args...);
}

}  // namespace

int64_t GuardedBlasCalls() { return guarded_calls.load(std::memory_order_relaxed); }
int LoadedBlasCopies() { return loaded_copies.load(std::memory_order_relaxed); }

void GuardedSgemm(char* ta, char* tb, int* m, int* n, int* k, float* alpha, const float* a,
                  int* lda, const float* b, int* ldb, float* beta, float* c, int* ldc) {
  Call(&Functions::sgemm, ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
}

}  // namespace crowdrl::policy

// The wrappers LibTorch's calls bind to (see the header; sgemm_ is in
// policy/matmul.cc).
extern "C" {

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

void dgemm_(char* ta, char* tb, int* m, int* n, int* k, double* alpha, const double* a, int* lda,
            const double* b, int* ldb, double* beta, double* c, int* ldc) {
  crowdrl::policy::Call(&crowdrl::policy::Functions::dgemm, ta, tb, m, n, k, alpha, a, lda, b,
                        ldb, beta, c, ldc);
}
void sgemv_(char* trans, int* m, int* n, float* alpha, const float* a, int* lda, const float* x,
            int* incx, float* beta, float* y, int* incy) {
  crowdrl::policy::Call(&crowdrl::policy::Functions::sgemv, trans, m, n, alpha, a, lda, x, incx,
                        beta, y, incy);
}
void dgemv_(char* trans, int* m, int* n, double* alpha, const double* a, int* lda,
            const double* x, int* incx, double* beta, double* y, int* incy) {
  crowdrl::policy::Call(&crowdrl::policy::Functions::dgemv, trans, m, n, alpha, a, lda, x, incx,
                        beta, y, incy);
}
void strsm_(char* side, char* uplo, char* trans, char* diag, int* m, int* n, float* alpha,
            const float* a, int* lda, float* b, int* ldb) {
  crowdrl::policy::Call(&crowdrl::policy::Functions::strsm, side, uplo, trans, diag, m, n, alpha,
                        a, lda, b, ldb);
}
void dtrsm_(char* side, char* uplo, char* trans, char* diag, int* m, int* n, double* alpha,
            const double* a, int* lda, double* b, int* ldb) {
  crowdrl::policy::Call(&crowdrl::policy::Functions::dtrsm, side, uplo, trans, diag, m, n, alpha,
                        a, lda, b, ldb);
}

}  // extern "C"
