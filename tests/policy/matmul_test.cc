// Tests for policy/matmul.h: LibTorch's float products through oneDNN equal
// OpenBLAS's to float rounding (every operand layout, alpha/beta, strided
// operands; the networks' forward and backward passes), bf16 rounds both
// inputs and accumulates in float32, concurrent products are reproducible,
// and the automatic choice falls back to OpenBLAS where oneDNN has no
// AVX-512 path. tests/CMakeLists.txt runs this binary three times: as the
// machine is, with ONEDNN_MAX_CPU_ISA=AVX2 and CROWDRL_MATMUL=onednn (oneDNN's
// AVX2 kernels), and with ONEDNN_MAX_CPU_ISA=AVX2 alone (auto falls back).
#include "policy/matmul.h"

#include <pthread.h>
#include <signal.h>
#include <torch/torch.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "common/signals.h"
#include "config/config.h"
#include "config/env_params.h"
#include "env/crowd_env.h"
#include "gtest/gtest.h"
#include "policy/networks.h"
#include "policy/policy.h"
#include "tests/policy/concurrent_products.h"

namespace crowdrl::policy {
namespace {

bool IsaCapped() { return std::getenv("ONEDNN_MAX_CPU_ISA") != nullptr; }
bool BackendForced() { return std::getenv("CROWDRL_MATMUL") != nullptr; }

// Runs `fn` with products on `backend`, then puts back the backend before.
template <typename Fn>
auto On(MatmulBackend backend, Fn fn) {
  const MatmulBackend before = ActiveMatmulBackend();
  SetMatmulBackend(backend);
  auto result = fn();
  SetMatmulBackend(before);
  return result;
}

// Every way LibTorch hands a product to sgemm_: both operands plain or
// transposed views, addmm's beta and alpha, operands that are column slices of
// wider matrices (leading dimension larger than the rows used), a single row
// and a single column.
std::vector<torch::Tensor> Products() {
  torch::manual_seed(3);
  const torch::Tensor a = torch::randn({37, 70});
  const torch::Tensor b = torch::randn({70, 45});
  const torch::Tensor wide = torch::randn({70, 90});
  const torch::Tensor bias = torch::randn({37, 45});
  return {
      torch::mm(a, b),
      torch::mm(b.t(), a.t()),
      torch::mm(a, b.t().contiguous().t()),
      torch::mm(a.t().contiguous().t(), b),
      torch::addmm(bias, a, b, /*beta=*/1.0, /*alpha=*/1.0),
      torch::addmm(bias, a, b, /*beta=*/0.5, /*alpha=*/-2.0),
      torch::mm(a, wide.slice(1, 10, 55)),
      torch::mm(wide.slice(1, 3, 40).t(), b),
      torch::mm(a.slice(0, 0, 1), b),
      torch::mm(a, b.slice(1, 0, 1)),
      torch::matmul(torch::randn({4, 9, 70}), b),  // batched rows
  };
}

TEST(MatmulTest, AutoUsesOneDnnExactlyWhereItsKernelsHaveAvx512) {
  if (BackendForced()) GTEST_SKIP() << "CROWDRL_MATMUL is set";
  const std::string isa = OneDnnIsaName();
  const bool avx512 = isa.rfind("avx512", 0) == 0;
  testing::internal::CaptureStderr();
  const MatmulCounters before = GetMatmulCounters();
  for (int i = 0; i < 3; ++i) (void)Products();
  const MatmulCounters after = GetMatmulCounters();
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(ActiveMatmulBackend(), avx512 ? MatmulBackend::kOneDnn : MatmulBackend::kOpenBlas)
      << isa;
  if (avx512) {
    EXPECT_GT(after.onednn_f32, before.onednn_f32);
    EXPECT_EQ(after.fallbacks, before.fallbacks);
    EXPECT_EQ(err.find("warning"), std::string::npos) << err;
  } else {
    // The current path, one warning line, every product counted.
    EXPECT_EQ(after.onednn_f32, before.onednn_f32);
    EXPECT_GT(after.openblas, before.openblas);
    EXPECT_EQ(after.fallbacks - before.fallbacks, after.openblas - before.openblas);
    EXPECT_NE(err.find("without AVX-512"), std::string::npos) << err;
    EXPECT_EQ(err.find("warning"), err.rfind("warning")) << "more than one warning: " << err;
  }
  if (IsaCapped()) {
    EXPECT_EQ(isa, "avx2");
  }
}

TEST(MatmulTest, OneDnnProductsEqualOpenBlasForEveryLayout) {
  const std::vector<torch::Tensor> blas = On(MatmulBackend::kOpenBlas, Products);
  const MatmulCounters before = GetMatmulCounters();
  const std::vector<torch::Tensor> dnnl = On(MatmulBackend::kOneDnn, Products);
  const MatmulCounters after = GetMatmulCounters();
  EXPECT_GE(after.onednn_f32 - before.onednn_f32, static_cast<int64_t>(blas.size()));
  EXPECT_EQ(after.fallbacks, before.fallbacks);
  ASSERT_EQ(blas.size(), dnnl.size());
  for (size_t i = 0; i < blas.size(); ++i) {
    SCOPED_TRACE(absl::StrCat("product ", i, ", oneDNN kernels for ", OneDnnIsaName()));
    EXPECT_TRUE(torch::allclose(dnnl[i], blas[i], 1e-5, 1e-4))
        << (dnnl[i] - blas[i]).abs().max().item<float>();
  }
  if (IsaCapped()) {
    EXPECT_EQ(OneDnnIsaName(), "avx2");
  }
}

TEST(MatmulTest, AZeroBetaIgnoresWhatTheOutputHeld) {
  torch::manual_seed(4);
  const torch::Tensor a = torch::randn({40, 64});
  const torch::Tensor b = torch::randn({64, 48});
  torch::Tensor out = torch::full({40, 48}, std::nanf(""));
  On(MatmulBackend::kOneDnn, [&] { return torch::mm_out(out, a, b); });
  EXPECT_TRUE(torch::isfinite(out).all().item<bool>());
  EXPECT_TRUE(torch::allclose(out, On(MatmulBackend::kOpenBlas, [&] { return torch::mm(a, b); }),
                              1e-5, 1e-4));
}

TEST(MatmulTest, Bf16RoundsBothInputsToNearestEvenAndAccumulatesInFloat) {
  torch::manual_seed(5);
  const torch::Tensor a = torch::randn({96, 256});
  const torch::Tensor b = torch::randn({256, 80});
  const torch::Tensor f32 = On(MatmulBackend::kOneDnn, [&] { return torch::mm(a, b); });
  const MatmulCounters before = GetMatmulCounters();
  const torch::Tensor bf16 = On(MatmulBackend::kOneDnn, [&] {
    const ScopedBf16Products scope;
    return torch::mm(a, b);
  });
  const MatmulCounters after = GetMatmulCounters();
  if (!OneDnnHasBf16()) {
    // No bf16 kernels: float32, counted, not a different result.
    EXPECT_TRUE(torch::equal(bf16, f32));
    EXPECT_GT(after.fallbacks, before.fallbacks);
    return;
  }
  EXPECT_EQ(after.onednn_bf16 - before.onednn_bf16, 1);
  // The product of the rounded inputs, in double.
  const torch::Tensor reference =
      torch::mm(a.to(torch::kBFloat16).to(torch::kDouble), b.to(torch::kBFloat16).to(torch::kDouble));
  EXPECT_LT((bf16.to(torch::kDouble) - reference).abs().max().item<double>(), 1e-3);
  // ... which the float32 product is not (so the rounding did happen).
  EXPECT_GT((f32.to(torch::kDouble) - reference).abs().max().item<double>(), 1e-2);

  // Halfway cases round to even: 1 + 2^-8 lies between 1 and 1 + 2^-7 (goes
  // down), 1 + 3 * 2^-8 between 1 + 2^-7 and 1 + 2^-6 (goes up); times an
  // identity each output is the rounded input itself. 67 columns of 67: the
  // rounding runs 16 floats at a time, and the last 3 of each column one by
  // one.
  torch::Tensor halfway = torch::empty({67, 67});
  halfway.slice(1, 0, 33).fill_(1.0f + std::ldexp(1.0f, -8));
  halfway.slice(1, 33, 67).fill_(-(1.0f + 3 * std::ldexp(1.0f, -8)));
  const torch::Tensor rounded = On(MatmulBackend::kOneDnn, [&] {
    const ScopedBf16Products scope;
    return torch::mm(halfway, torch::eye(67));
  });
  EXPECT_EQ(rounded[0][0].item<float>(), 1.0f);
  EXPECT_EQ(rounded[5][40].item<float>(), -(1.0f + std::ldexp(1.0f, -6)));
  EXPECT_EQ(rounded[66][66].item<float>(), -(1.0f + std::ldexp(1.0f, -6)));
  EXPECT_EQ(rounded[66][0].item<float>(), 1.0f);
  EXPECT_TRUE(torch::equal(rounded, halfway.to(torch::kBFloat16).to(torch::kFloat32)));
}

TEST(MatmulTest, Bf16LeavesSmallProductsAndOtherThreadsInFloat32) {
  torch::manual_seed(6);
  // 8 x 384: the GRU's per-step product for a minibatch's envs; reuse
  // 2 / (1/8 + 1/384) < 32.
  const torch::Tensor h = torch::randn({8, 128});
  const torch::Tensor w = torch::randn({128, 384});
  const torch::Tensor big_a = torch::randn({96, 128});
  SetMatmulBackend(MatmulBackend::kOneDnn);
  const torch::Tensor small_f32 = torch::mm(h, w);
  const torch::Tensor big_f32 = torch::mm(big_a, w);
  const ScopedBf16Products scope;
  EXPECT_TRUE(torch::equal(torch::mm(h, w), small_f32));
  torch::Tensor other_thread;
  std::thread([&] { other_thread = torch::mm(big_a, w); }).join();
  EXPECT_TRUE(torch::equal(other_thread, big_f32)) << "the scope is per thread";
  if (OneDnnHasBf16()) {
    EXPECT_FALSE(torch::equal(torch::mm(big_a, w), big_f32));
  }
}

// Two threads multiplying at once get exactly the product one thread gets,
// in float32 and in bf16.
TEST(MatmulTest, ConcurrentOneDnnProductsEqualTheSerialOne) {
  SetMatmulBackend(MatmulBackend::kOneDnn);
  torch::manual_seed(7);
  const torch::Tensor a = torch::rand({96, 160});
  const torch::Tensor b = torch::rand({160, 96});
  for (const bool bf16 : {false, true}) {
    SCOPED_TRACE(bf16 ? "bf16" : "f32");
    torch::Tensor reference;
    {
      const ScopedBf16Products scope(bf16);
      reference = torch::mm(a, b);
    }
    const ConcurrentProducts r = RunConcurrently(
        [&] {
          const ScopedBf16Products scope(bf16);
          return torch::mm(a, b);
        },
        reference, 4000);
    EXPECT_EQ(r.wrong, 0) << "of " << r.done;
    EXPECT_GT(r.done, 500);
  }
}

// A signal whose handler runs while oneDNN multiplies on that thread must not
// touch the heap. oneDNN 2.6's AVX-512 f32 GEMM points the stack pointer into
// a heap buffer while it runs (uxlfoundation/oneDNN#4845), so before
// policy/matmul.cc gave each computing thread an alternate signal stack a
// learner stopped with SIGTERM mid-update died of "corrupted size vs.
// prev_size" about one time in three. Here one thread multiplies while
// another signals it thousands of times; the handler, installed with
// SA_ONSTACK as crowdrl's are, writes a frame's worth of stack.
volatile sig_atomic_t handled = 0;
void StackHungryHandler(int) {
  volatile char frame[2048];
  for (size_t i = 0; i < sizeof(frame); i += 64) frame[i] = static_cast<char>(i);
  handled = handled + 1;
}

TEST(MatmulTest, SignalsDuringOneDnnProductsLeaveTheHeapIntact) {
  SetMatmulBackend(MatmulBackend::kOneDnn);
  struct sigaction action {}, previous{};
  action.sa_handler = StackHungryHandler;
  action.sa_flags = SA_ONSTACK;
  sigemptyset(&action.sa_mask);
  ASSERT_EQ(sigaction(SIGUSR1, &action, &previous), 0);
  torch::manual_seed(9);
  const torch::Tensor a = torch::rand({256, 512});
  const torch::Tensor b = torch::rand({512, 256});
  const torch::Tensor reference = torch::mm(a, b);
  std::atomic<bool> stop{false};
  std::atomic<int> wrong{0}, products{0};
  std::thread worker([&] {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
    while (std::chrono::steady_clock::now() < deadline && products.load() < 20000) {
      std::vector<torch::Tensor> held;  // heap traffic between the products
      for (int i = 0; i < 4; ++i) held.push_back(torch::mm(a, b));
      for (const torch::Tensor& c : held) {
        if (!torch::equal(c, reference)) wrong.fetch_add(1);
      }
      products.fetch_add(4);
    }
    stop = true;
  });
  const pthread_t target = worker.native_handle();
  int sent = 0;
  while (!stop.load() && sent < 200000) {
    pthread_kill(target, SIGUSR1);
    ++sent;
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  worker.join();
  sigaction(SIGUSR1, &previous, nullptr);
  EXPECT_EQ(wrong.load(), 0);
  EXPECT_GT(products.load(), 100);
  EXPECT_GT(handled, 100) << "the signals did arrive";
}

TEST(MatmulTest, CrowdrlsStopHandlersRunOnTheAlternateStack) {
  InstallStopSignalHandlers();
  for (const int sig : {SIGTERM, SIGINT, SIGHUP}) {
    struct sigaction action {};
    ASSERT_EQ(sigaction(sig, nullptr, &action), 0);
    EXPECT_NE(action.sa_flags & SA_ONSTACK, 0) << "signal " << sig;
  }
}

v1::RunConfig Config(const std::string& kind) {
  auto config = LoadRunConfig("", {"policy.kind=" + kind, "env.human_num=20"});
  EXPECT_TRUE(config.ok()) << config.status();
  return *config;
}

// Observations of 4 envs x 5 steps (time-major), from real episodes.
torch::Tensor Observations(const v1::RunConfig& config) {
  std::vector<env::CrowdEnv> envs;
  for (int e = 0; e < 4; ++e) {
    envs.emplace_back(ToEnvParams(config.env()), ToRewardParams(config.reward()));
    envs.back().Reset(1425 + e);
  }
  std::vector<torch::Tensor> rows;
  for (int t = 0; t < 5; ++t) {
    for (env::CrowdEnv& env : envs) {
      rows.push_back(torch::tensor(env.observation()));
      if (!env.done()) env.Step({0.3, 0.2});
    }
  }
  return torch::stack(rows);
}

struct Pass {
  torch::Tensor mean, value;
  std::vector<torch::Tensor> grads;
};

// Forward over the sequence, a loss of every output, backward.
Pass ForwardBackward(ActorCritic& net, const torch::Tensor& obs) {
  const int64_t envs = 4;
  for (torch::Tensor& p : net->parameters()) p.mutable_grad() = torch::Tensor();
  const torch::Tensor hidden = torch::zeros({envs, net->dims().gru_hidden});
  torch::Tensor starts = torch::zeros({obs.size(0)});
  starts.slice(0, 0, envs).fill_(1.0f);
  const ActorCriticOutput out = net->Forward(obs, hidden, starts);
  (out.mean.pow(2).sum() + out.value.sum() + out.hidden.sum()).backward();
  Pass pass{out.mean.detach(), out.value.detach(), {}};
  // (log_std takes no part in this loss: no gradient.)
  for (const torch::Tensor& p : net->parameters()) {
    pass.grads.push_back(p.grad().defined() ? p.grad().clone() : torch::zeros_like(p));
  }
  return pass;
}

// Outputs within rtol of the reference, relative to the output's largest
// magnitude; each gradient within rtol in norm, ||g - g_ref|| / ||g_ref||,
// where ||g_ref|| is floored at 1 % of the largest gradient norm of the
// network (a gradient that is zero in exact arithmetic, such as the
// attention keys' bias under softmax, is rounding noise in both).
void ExpectClose(const Pass& got, const Pass& want, double rtol, const std::string& what) {
  SCOPED_TRACE(what);
  auto rel = [](const torch::Tensor& a, const torch::Tensor& b) {
    return (a - b).abs().max().item<double>() / (b.abs().max().item<double>() + 1e-12);
  };
  EXPECT_LT(rel(got.mean, want.mean), rtol);
  EXPECT_LT(rel(got.value, want.value), rtol);
  ASSERT_EQ(got.grads.size(), want.grads.size());
  double largest = 0;
  for (const torch::Tensor& g : want.grads) largest = std::max(largest, g.norm().item<double>());
  double worst = 0;
  for (size_t i = 0; i < got.grads.size(); ++i) {
    const double scale = std::max(want.grads[i].norm().item<double>(), 0.01 * largest);
    const double error = (got.grads[i] - want.grads[i]).norm().item<double>() / scale;
    worst = std::max(worst, error);
    EXPECT_LT(error, rtol) << "parameter " << i << " of " << got.grads.size();
  }
  std::printf("%s: worst gradient error %.3g (tolerance %g)\n", what.c_str(), worst, rtol);
}

TEST(MatmulTest, NetworksForwardAndBackwardAgreeAcrossBackends) {
  for (const char* kind : {"lite", "crowdnav", "dsrnn"}) {
    SCOPED_TRACE(absl::StrCat(kind, ", oneDNN kernels for ", OneDnnIsaName()));
    const v1::RunConfig config = Config(kind);
    torch::manual_seed(8);
    auto net = MakeNetwork(config);
    ASSERT_TRUE(net.ok());
    const torch::Tensor obs = Observations(config);
    const Pass blas = On(MatmulBackend::kOpenBlas, [&] { return ForwardBackward(*net, obs); });
    const Pass dnnl = On(MatmulBackend::kOneDnn, [&] { return ForwardBackward(*net, obs); });
    ExpectClose(dnnl, blas, 1e-4, "oneDNN f32 against OpenBLAS");
    if (!OneDnnHasBf16()) continue;
    // bf16: close to float32, not equal. Each input keeps 8 significant bits
    // (relative rounding <= 2^-9); through the layers and the GRU's 5 steps
    // the gradients' norm errors were 0.027 (lite), 0.044 (crowdnav) and
    // 0.075 (dsrnn) here; a wrong operand or transpose gives errors near 1.
    const Pass bf16 = On(MatmulBackend::kOneDnn, [&] {
      const ScopedBf16Products scope;
      return ForwardBackward(*net, obs);
    });
    ExpectClose(bf16, blas, 0.15, "oneDNN bf16 against OpenBLAS");
    EXPECT_FALSE(torch::equal(bf16.value, dnnl.value));
  }
}

TEST(MatmulTest, TheDescriptionNamesTheBackendAndTheIsa) {
  SetMatmulBackend(MatmulBackend::kOneDnn);
  EXPECT_NE(MatmulDescription().find("oneDNN 2."), std::string::npos) << MatmulDescription();
  EXPECT_NE(MatmulDescription().find(OneDnnIsaName()), std::string::npos);
  SetMatmulBackend(MatmulBackend::kOpenBlas);
  EXPECT_EQ(MatmulDescription().rfind("OpenBLAS", 0), 0u) << MatmulDescription();
}

TEST(MatmulTest, AnUnknownBackendNameIsRefused) {
  if (BackendForced()) GTEST_SKIP() << "CROWDRL_MATMUL is set";
  ASSERT_EQ(setenv("CROWDRL_MATMUL", "mkl", 1), 0);
  const absl::StatusOr<MatmulBackend> backend = MatmulBackendFromEnvironment();
  unsetenv("CROWDRL_MATMUL");
  EXPECT_EQ(backend.status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace crowdrl::policy
