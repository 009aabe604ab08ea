// Where the process's float matrix products run.
//
// LibTorch multiplies float matrices through the Fortran BLAS call sgemm_;
// every binary that links crowdrl_policy defines sgemm_ itself
// (policy/matmul.cc), so each of LibTorch's products — the networks' linear
// layers forward and backward, the GRU's per-step products, the actors'
// inference step — comes here and goes to one of two libraries:
//
//   kOneDnn    oneDNN's GEMM (dnnl_sgemm; libdnnl2, already a dependency of
//              Debian's LibTorch), which picks its kernels from the CPU's
//              flags at run time (AVX-512 where the CPU has it);
//   kOpenBlas  the OpenBLAS that LibTorch links (policy/blas_guard.h), held
//              to its AVX2 kernels on this project's machines.
//
// The backend is chosen once per process, at the first product, from the
// environment variable CROWDRL_MATMUL: "onednn", "openblas", or "auto"
// (unset): oneDNN where its kernels use AVX-512 (dnnl_get_effective_cpu_isa,
// which honours ONEDNN_MAX_CPU_ISA), else OpenBLAS, with one warning line.
// oneDNN runs a product with the calling thread's OpenMP thread count, which
// is LibTorch's intra-op thread count (torch::set_num_threads; 1 unless a
// command sets more), as LibTorch's own ops do: one product is one thread's
// work, and parallelism comes from ppo.update_threads and the actors.
//
// bf16 (ScopedBf16Products): on the thread that holds the scope, the products
// big enough to reuse each input element at least kBf16MinReuse times take
// both inputs rounded to bfloat16 (round to nearest even) and accumulate in
// float32 (oneDNN's dnnl_gemm_bf16bf16f32); the output stays float32, and
// nothing else in the computation changes precision. Smaller products (the
// GRU's per-step [B, G] x [G, 3G] with a minibatch's few envs) stay float32:
// rounding their weights would cost more than the product.
//
// oneDNN 2.6's AVX-512 GEMM points the stack pointer into a heap buffer while
// it runs, so every thread that runs a oneDNN product gets an alternate
// signal stack (once), and a signal handler in a crowdrl process must be
// installed with SA_ONSTACK (common/signals.cc's are) or it may corrupt the
// heap.
//
// Failure never crashes and never changes a result silently: a product
// oneDNN refuses runs in OpenBLAS; a bf16 product oneDNN cannot run (no
// bf16-capable ISA, the function missing) runs in float32. Each such product
// is counted (MatmulCounters::fallbacks) and the first of each kind prints
// one warning line to stderr.
#ifndef CROWDRL_POLICY_MATMUL_H_
#define CROWDRL_POLICY_MATMUL_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"

namespace crowdrl::policy {

enum class MatmulBackend { kOpenBlas, kOneDnn };

// CROWDRL_MATMUL as a backend: auto resolved on this CPU. An unknown value
// is an InvalidArgumentError naming the accepted ones (commands check it at
// start; the products themselves then treat it as auto).
absl::StatusOr<MatmulBackend> MatmulBackendFromEnvironment();

// The backend products go to (chosen at the first call).
MatmulBackend ActiveMatmulBackend();
// Products from now on go to `backend` (tests and benchmarks compare the
// two in one process). Thread-safe; a product already running finishes where
// it started.
void SetMatmulBackend(MatmulBackend backend);

// A product qualifies for bf16 when 2/(1/M + 1/N) >= kBf16MinReuse, M and N
// the output's sizes (each element of op(A) [M, K] is used N times, each of
// op(B) [K, N] M times).
inline constexpr double kBf16MinReuse = 32.0;

// While an instance lives, this thread's qualifying products take bf16
// inputs (only with the oneDNN backend). Nests; not shared across threads.
class ScopedBf16Products {
 public:
  explicit ScopedBf16Products(bool enable = true);
  ~ScopedBf16Products();
  ScopedBf16Products(const ScopedBf16Products&) = delete;
  ScopedBf16Products& operator=(const ScopedBf16Products&) = delete;

 private:
  bool previous_;
};

// Whether this CPU's oneDNN runs bf16 products in hardware (AVX512_BF16 or
// newer; without it oneDNN's bf16 GEMM is unavailable and bf16 requests fall
// back to float32).
bool OneDnnHasBf16();

// Products since the process started, by where they ran.
struct MatmulCounters {
  int64_t onednn_f32 = 0;
  int64_t onednn_bf16 = 0;
  int64_t openblas = 0;  // including the fallbacks
  int64_t fallbacks = 0;  // refused by oneDNN, or bf16 run as f32
};
MatmulCounters GetMatmulCounters();

// One line for logs and `crowdrl bench learner`: the backend, oneDNN's
// version and the instruction set its kernels use, e.g.
// "oneDNN 2.6.3 GEMM (dnnl_sgemm; kernels for avx512_core_bf16)".
std::string MatmulDescription();

// oneDNN's name for the instruction set its kernels dispatch to here.
std::string OneDnnIsaName();

}  // namespace crowdrl::policy

#endif  // CROWDRL_POLICY_MATMUL_H_
