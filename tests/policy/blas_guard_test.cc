#include "policy/blas_guard.h"

#include <torch/torch.h>

#include "gtest/gtest.h"
#include "policy/matmul.h"
#include "tests/policy/concurrent_products.h"

namespace crowdrl::policy {
namespace {

// The guard serves the products that do not go to oneDNN (policy/matmul.h):
// these tests send them to OpenBLAS.
TEST(BlasGuardTest, LibTorchMatrixProductsGoThroughTheGuard) {
  SetMatmulBackend(MatmulBackend::kOpenBlas);
  torch::manual_seed(1);
  const torch::Tensor a = torch::randn({64, 48});
  const torch::Tensor b = torch::randn({48, 32});
  const torch::Tensor x = torch::randn({48});
  const int64_t before = GuardedBlasCalls();
  const torch::Tensor c = torch::mm(a, b);
  const int64_t after_mm = GuardedBlasCalls();
  const torch::Tensor y = torch::mv(a, x);
  const int64_t after_mv = GuardedBlasCalls();
  EXPECT_GT(after_mm, before) << "torch::mm did not call this binary's sgemm_";
  EXPECT_GT(after_mv, after_mm) << "torch::mv did not call this binary's sgemv_";
  // The wrappers pass the real library's results through.
  EXPECT_NEAR(c[3][5].item<float>(), (a[3] * b.select(1, 5)).sum().item<float>(), 1e-4);
  EXPECT_NEAR(y[7].item<float>(), (a[7] * x).sum().item<float>(), 1e-4);
}

// Two threads multiplying at once get exactly the product one thread gets,
// bit for bit, whichever copy of the library computed it. Unguarded, Debian's
// serial OpenBLAS gave a wrong product in about 1 of 100-4,000 calls here
// (more on an idle machine).
TEST(BlasGuardTest, ConcurrentProductsEqualTheSerialOne) {
  SetMatmulBackend(MatmulBackend::kOpenBlas);
  torch::manual_seed(2);
  const torch::Tensor a = torch::rand({96, 96});
  const torch::Tensor b = torch::rand({96, 96});
  const torch::Tensor reference = torch::mm(a, b);
  const ConcurrentProducts r = RunConcurrently([&] { return torch::mm(a, b); }, reference, 20000);
  EXPECT_EQ(r.wrong, 0) << "of " << r.done << " concurrent products";
  EXPECT_GT(r.done, 1000);
  // The overlapping calls ran in a second copy of the library rather than
  // waiting (a fallback that is correct, but serial).
  EXPECT_GE(LoadedBlasCopies(), 2);
}

}  // namespace
}  // namespace crowdrl::policy
