#include "policy/matmul.h"

#include <ATen/Parallel.h>
#include <dlfcn.h>
#include <immintrin.h>
#include <signal.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "oneapi/dnnl/dnnl.h"
#include "policy/blas_guard.h"

namespace crowdrl::policy {
namespace {

// oneDNN 2.6 exports its bf16 GEMM (row-major, as dnnl_sgemm) without
// declaring it in a public header (its own tests and Intel's framework
// extensions declare it as here). Found at run time, so a libdnnl without it
// means float32 products, not a binary that does not start.
using Bf16GemmFn = dnnl_status_t (*)(char transa, char transb, dnnl_dim_t m, dnnl_dim_t n,
                                     dnnl_dim_t k, float alpha, const uint16_t* a,
                                     dnnl_dim_t lda, const uint16_t* b, dnnl_dim_t ldb,
                                     float beta, float* c, dnnl_dim_t ldc);

Bf16GemmFn FindBf16Gemm() {
  static const Bf16GemmFn fn =
      reinterpret_cast<Bf16GemmFn>(dlsym(RTLD_DEFAULT, "dnnl_gemm_bf16bf16f32"));
  return fn;
}

bool HasIsa(dnnl_cpu_isa_t have, dnnl_cpu_isa_t want) {
  return (static_cast<unsigned>(have) & static_cast<unsigned>(want)) ==
         static_cast<unsigned>(want);
}

dnnl_cpu_isa_t EffectiveIsa() {
  static const dnnl_cpu_isa_t isa = dnnl_get_effective_cpu_isa();
  return isa;
}

// -1: not chosen yet; else a MatmulBackend.
std::atomic<int> backend_state{-1};
// Set when "auto" chose OpenBLAS because oneDNN has no AVX-512 path here: its
// products count as fallbacks.
std::atomic<bool> auto_fell_back{false};
std::once_flag choose_once;

std::atomic<int64_t> onednn_f32{0};
std::atomic<int64_t> onednn_bf16{0};
std::atomic<int64_t> openblas{0};
std::atomic<int64_t> fallbacks{0};

thread_local bool bf16_products = false;

void Warn(std::once_flag& once, const std::string& line) {
  std::call_once(once, [&] { std::fprintf(stderr, "crowdrl: warning: %s\n", line.c_str()); });
}

// CROWDRL_MATMUL's value: a backend, nullopt for auto (unset, empty or
// "auto"), or an error.
absl::StatusOr<std::optional<MatmulBackend>> ParseBackend(const char* value) {
  const std::string v = value == nullptr ? "" : absl::AsciiStrToLower(value);
  if (v.empty() || v == "auto") return std::nullopt;
  if (v == "onednn") return MatmulBackend::kOneDnn;
  if (v == "openblas") return MatmulBackend::kOpenBlas;
  return absl::InvalidArgumentError(absl::StrCat(
      "CROWDRL_MATMUL must be one of auto, onednn, openblas, got \"", value, "\""));
}

MatmulBackend AutoBackend() {
  return HasIsa(EffectiveIsa(), dnnl_cpu_isa_avx512_core) ? MatmulBackend::kOneDnn
                                                          : MatmulBackend::kOpenBlas;
}

MatmulBackend ChooseBackend() {
  // oneDNN runs a product with the calling thread's OpenMP thread count.
  // LibTorch sets that count (its intra-op threads, 1 by default here) when
  // it first needs it; until then OpenMP's own default is every core. Make
  // sure it has, so the first products are not the only ones on 2 threads.
  (void)at::get_num_threads();
  absl::StatusOr<std::optional<MatmulBackend>> parsed = ParseBackend(std::getenv("CROWDRL_MATMUL"));
  if (!parsed.ok()) {
    static std::once_flag once;
    Warn(once, absl::StrCat(parsed.status().message(), "; using auto"));
    parsed = std::optional<MatmulBackend>();
  }
  if (parsed->has_value()) return **parsed;
  const MatmulBackend backend = AutoBackend();
  if (backend == MatmulBackend::kOpenBlas) {
    auto_fell_back.store(true, std::memory_order_relaxed);
    static std::once_flag once;
    Warn(once, absl::StrCat("oneDNN's kernels on this CPU are ", OneDnnIsaName(),
                            ", without AVX-512: matrix products run in OpenBLAS "
                            "(CROWDRL_MATMUL=onednn uses oneDNN anyway)"));
  }
  return backend;
}

MatmulBackend Backend() {
  int state = backend_state.load(std::memory_order_acquire);
  if (state < 0) {
    std::call_once(choose_once, [] {
      backend_state.store(static_cast<int>(ChooseBackend()), std::memory_order_release);
    });
    state = backend_state.load(std::memory_order_acquire);
  }
  return static_cast<MatmulBackend>(state);
}

// oneDNN 2.6's AVX-512 f32 GEMM kernel points the stack pointer into a heap
// buffer while it runs (uxlfoundation/oneDNN#4845, fixed in oneDNN 3.11.2),
// so a signal handler that runs on that thread meanwhile writes its frame
// into the heap: a learner stopped with SIGTERM mid-update died of heap
// corruption about one time in three. Every thread that runs a oneDNN
// product gets an alternate signal stack of its own (once, at its first
// product), and crowdrl's handlers are installed with SA_ONSTACK
// (common/signals.cc), so the kernel puts their frames there, whatever the
// stack pointer holds. (Blocking signals around each product instead cost
// two system calls per product, most of what `lite`'s small products gained
// on these VMs.) A handler installed without SA_ONSTACK is not protected.
class ThreadSignalStack {
 public:
  ThreadSignalStack() {
    stack_t current{};
    if (sigaltstack(nullptr, &current) == 0 && (current.ss_flags & SS_DISABLE) == 0) {
      return;  // the thread has one already
    }
    memory_ = std::make_unique<char[]>(kBytes);
    stack_t stack{};
    stack.ss_sp = memory_.get();
    stack.ss_size = kBytes;
    installed_ = sigaltstack(&stack, nullptr) == 0;
  }
  ~ThreadSignalStack() {
    if (!installed_) return;
    stack_t off{};
    off.ss_flags = SS_DISABLE;
    sigaltstack(&off, nullptr);  // before the memory goes
  }
  ThreadSignalStack(const ThreadSignalStack&) = delete;
  ThreadSignalStack& operator=(const ThreadSignalStack&) = delete;

 private:
  static constexpr size_t kBytes = 64 * 1024;  // a signal frame with AVX-512 state is ~3 KiB
  std::unique_ptr<char[]> memory_;
  bool installed_ = false;
};

void EnsureSignalStack() { thread_local const ThreadSignalStack stack; }

// float -> bfloat16, round to nearest even, NaN kept quiet, denormals to
// zero (as VCVTNEPS2BF16 does, so both paths round alike).
uint16_t ToBf16(float f) {
  uint32_t u;
  std::memcpy(&u, &f, sizeof(u));
  if ((u & 0x7f800000u) == 0) return static_cast<uint16_t>((u >> 16) & 0x8000u);
  if ((u & 0x7fffffffu) > 0x7f800000u) return static_cast<uint16_t>((u >> 16) | 0x0040u);
  u += 0x7fffu + ((u >> 16) & 1u);
  return static_cast<uint16_t>(u >> 16);
}

__attribute__((target("avx512f,avx512bf16"))) void ToBf16Avx512(const float* src, int64_t n,
                                                                   uint16_t* dst) {
  int64_t i = 0;
  for (; i + 16 <= n; i += 16) {
    const __m256bh v = _mm512_cvtneps_pbh(_mm512_loadu_ps(src + i));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(dst + i), reinterpret_cast<const __m256i&>(v));
  }
  for (; i < n; ++i) dst[i] = ToBf16(src[i]);
}

// The `cols` columns of `rows` floats at src (column stride ld), packed as
// bfloat16 into dst (column stride rows). Only called where OneDnnHasBf16(),
// i.e. on a CPU with AVX512_BF16.
void PackBf16(const float* src, int64_t rows, int64_t cols, int64_t ld, std::vector<uint16_t>& dst) {
  dst.resize(static_cast<size_t>(rows * cols));
  for (int64_t j = 0; j < cols; ++j) ToBf16Avx512(src + j * ld, rows, dst.data() + j * rows);
}

char Op(char t) { return (t == 'N' || t == 'n') ? 'N' : 'T'; }  // 'C' is 'T' for reals

bool QualifiesForBf16(int m, int n) {
  return 2.0 / (1.0 / m + 1.0 / n) >= kBf16MinReuse;
}

// The column-major product of sgemm_ as oneDNN's row-major call: C^T =
// op(B)^T op(A)^T, i.e. the operands swapped, which oneDNN swaps back.
bool OneDnnBf16(char ta, char tb, int m, int n, int k, float alpha, const float* a, int lda,
                const float* b, int ldb, float beta, float* c, int ldc) {
  const Bf16GemmFn gemm = FindBf16Gemm();
  if (gemm == nullptr || !OneDnnHasBf16()) {
    static std::once_flag once;
    Warn(once, absl::StrCat("bf16 products need oneDNN's bf16 GEMM with AVX512_BF16 (here: ",
                            OneDnnIsaName(), gemm == nullptr ? ", function missing" : "",
                            "): they run in float32"));
    return false;
  }
  thread_local std::vector<uint16_t> a16, b16;
  const int a_rows = ta == 'N' ? m : k, a_cols = ta == 'N' ? k : m;
  const int b_rows = tb == 'N' ? k : n, b_cols = tb == 'N' ? n : k;
  PackBf16(a, a_rows, a_cols, lda, a16);
  PackBf16(b, b_rows, b_cols, ldb, b16);
  EnsureSignalStack();
  const dnnl_status_t status =
      gemm(tb, ta, n, m, k, alpha, b16.data(), b_rows, a16.data(), a_rows, beta, c, ldc);
  if (status != dnnl_success) {
    static std::once_flag once;
    Warn(once, absl::StrCat("oneDNN's bf16 GEMM refused a ", m, "x", n, "x", k,
                            " product (status ", static_cast<int>(status),
                            "); such products run in float32"));
    return false;
  }
  return true;
}

}  // namespace

absl::StatusOr<MatmulBackend> MatmulBackendFromEnvironment() {
  const absl::StatusOr<std::optional<MatmulBackend>> parsed =
      ParseBackend(std::getenv("CROWDRL_MATMUL"));
  if (!parsed.ok()) return parsed.status();
  return parsed->value_or(AutoBackend());
}

MatmulBackend ActiveMatmulBackend() { return Backend(); }

void SetMatmulBackend(MatmulBackend backend) {
  Backend();  // the first choice (and its warning) happens once either way
  auto_fell_back.store(false, std::memory_order_relaxed);
  backend_state.store(static_cast<int>(backend), std::memory_order_release);
}

ScopedBf16Products::ScopedBf16Products(bool enable) : previous_(bf16_products) {
  bf16_products = enable;
}
ScopedBf16Products::~ScopedBf16Products() { bf16_products = previous_; }

bool OneDnnHasBf16() { return HasIsa(EffectiveIsa(), dnnl_cpu_isa_avx512_core_bf16); }

MatmulCounters GetMatmulCounters() {
  MatmulCounters c;
  c.onednn_f32 = onednn_f32.load(std::memory_order_relaxed);
  c.onednn_bf16 = onednn_bf16.load(std::memory_order_relaxed);
  c.openblas = openblas.load(std::memory_order_relaxed);
  c.fallbacks = fallbacks.load(std::memory_order_relaxed);
  return c;
}

std::string OneDnnIsaName() {
  switch (EffectiveIsa()) {
    case dnnl_cpu_isa_sse41: return "sse41";
    case dnnl_cpu_isa_avx: return "avx";
    case dnnl_cpu_isa_avx2: return "avx2";
    case dnnl_cpu_isa_avx2_vnni: return "avx2_vnni";
    case dnnl_cpu_isa_avx512_mic: return "avx512_mic";
    case dnnl_cpu_isa_avx512_mic_4ops: return "avx512_mic_4ops";
    case dnnl_cpu_isa_avx512_core: return "avx512_core";
    case dnnl_cpu_isa_avx512_core_vnni: return "avx512_core_vnni";
    case dnnl_cpu_isa_avx512_core_bf16: return "avx512_core_bf16";
    case dnnl_cpu_isa_avx512_core_amx: return "avx512_core_amx";
    default: return absl::StrCat("isa 0x", absl::Hex(static_cast<unsigned>(EffectiveIsa())));
  }
}

std::string MatmulDescription() {
  const dnnl_version_t* v = dnnl_version();
  const std::string onednn =
      absl::StrCat("oneDNN ", v->major, ".", v->minor, ".", v->patch, " GEMM (dnnl_sgemm",
                   FindBf16Gemm() != nullptr && OneDnnHasBf16() ? ", dnnl_gemm_bf16bf16f32" : "",
                   "; kernels for ", OneDnnIsaName(), ")");
  if (Backend() == MatmulBackend::kOneDnn) return onednn;
  return absl::StrCat("OpenBLAS through the guard (policy/blas_guard.h); not ", onednn);
}

}  // namespace crowdrl::policy

// The sgemm_ LibTorch's float products bind to (see the header).
extern "C" {

void sgemm_(char* ta, char* tb, int* m, int* n, int* k, float* alpha, const float* a, int* lda,
            const float* b, int* ldb, float* beta, float* c, int* ldc);

void sgemm_(char* ta, char* tb, int* m, int* n, int* k, float* alpha, const float* a, int* lda,
            const float* b, int* ldb, float* beta, float* c, int* ldc) {
  namespace p = crowdrl::policy;
  if (p::Backend() == p::MatmulBackend::kOneDnn && *m > 0 && *n > 0 && *k > 0) {
    const char opa = p::Op(*ta), opb = p::Op(*tb);
    if (p::bf16_products && p::QualifiesForBf16(*m, *n)) {
      if (p::OneDnnBf16(opa, opb, *m, *n, *k, *alpha, a, *lda, b, *ldb, *beta, c, *ldc)) {
        p::onednn_bf16.fetch_add(1, std::memory_order_relaxed);
        return;
      }
      p::fallbacks.fetch_add(1, std::memory_order_relaxed);
    }
    p::EnsureSignalStack();
    const dnnl_status_t status =
        dnnl_sgemm(opb, opa, *n, *m, *k, *alpha, b, *ldb, a, *lda, *beta, c, *ldc);
    if (status == dnnl_success) {
      p::onednn_f32.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    static std::once_flag once;
    p::Warn(once, absl::StrCat("oneDNN refused a ", *m, "x", *n, "x", *k, " product (status ",
                               static_cast<int>(status),
                               "); such products run in OpenBLAS"));
    p::fallbacks.fetch_add(1, std::memory_order_relaxed);
  } else if (p::auto_fell_back.load(std::memory_order_relaxed)) {
    p::fallbacks.fetch_add(1, std::memory_order_relaxed);
  }
  p::openblas.fetch_add(1, std::memory_order_relaxed);
  p::GuardedSgemm(ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
}

}  // extern "C"
