// Shared by the tests of the two product backends (blas_guard_test.cc,
// matmul_test.cc): products computed by two threads at once, compared with
// one computed alone.
#ifndef CROWDRL_TESTS_POLICY_CONCURRENT_PRODUCTS_H_
#define CROWDRL_TESTS_POLICY_CONCURRENT_PRODUCTS_H_

#include <torch/torch.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <thread>
#include <vector>

namespace crowdrl::policy {

struct ConcurrentProducts {
  int wrong = 0;  // results not bit-identical to the reference
  int done = 0;
};

// Two threads each call `product` up to `iterations` times (for at most
// `seconds`) and compare every result with `reference` bit for bit.
inline ConcurrentProducts RunConcurrently(const std::function<torch::Tensor()>& product,
                                          const torch::Tensor& reference, int iterations,
                                          double seconds = 20) {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  std::atomic<int> wrong{0}, done{0};
  auto work = [&] {
    for (int i = 0; i < iterations && std::chrono::steady_clock::now() < deadline; ++i) {
      if (!torch::equal(product(), reference)) wrong.fetch_add(1);
      done.fetch_add(1);
    }
  };
  std::vector<std::thread> threads;
  for (int k = 0; k < 2; ++k) threads.emplace_back(work);
  for (std::thread& t : threads) t.join();
  return {wrong.load(), done.load()};
}

}  // namespace crowdrl::policy

#endif  // CROWDRL_TESTS_POLICY_CONCURRENT_PRODUCTS_H_
