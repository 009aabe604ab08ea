// A float32 tensor of one value, for building chunks by hand in tests and
// the fuzz seed writer.
#ifndef CROWDRL_TESTS_TENSOR_FILL_H_
#define CROWDRL_TESTS_TENSOR_FILL_H_

#include <cstdint>
#include <vector>

#include "common/tensor_codec.h"
#include "crowdrl/v1/learner.pb.h"

namespace crowdrl::testing {

inline void FillFloatTensor(const std::vector<int64_t>& shape, float value, v1::Tensor* out) {
  int64_t n = 1;
  for (int64_t s : shape) n *= s;
  const std::vector<float> data(static_cast<size_t>(n), value);
  EncodeFloatTensor(data.data(), shape, out);
}

}  // namespace crowdrl::testing

#endif  // CROWDRL_TESTS_TENSOR_FILL_H_
