// v1::Tensor <-> flat float buffers: raw little-endian bytes + dtype + shape
// (proto/crowdrl/v1/learner.proto). No LibTorch here, so the learner's
// validation of untrusted chunks runs without it.
#ifndef CROWDRL_COMMON_TENSOR_CODEC_H_
#define CROWDRL_COMMON_TENSOR_CODEC_H_

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "crowdrl/v1/learner.pb.h"

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the tensor wire format is little-endian; add byte swapping for this host");

namespace crowdrl {

// Writes product(shape) floats from data.
void EncodeFloatTensor(const float* data, absl::Span<const int64_t> shape, v1::Tensor* out);

// OK when t is float32 of exactly `shape` with the matching byte count and
// every value finite; else INVALID_ARGUMENT naming `name`, e.g.
// "observations: shape [30, 8, 12], expected [30, 8, 13]".
absl::Status CheckFloatTensor(const v1::Tensor& t, absl::Span<const int64_t> shape,
                              absl::string_view name);

// The values of a float32 tensor (its byte count must be a multiple of 4).
std::vector<float> DecodeFloats(const v1::Tensor& t);
// Copies them into out (t.data().size() / 4 floats).
void CopyFloats(const v1::Tensor& t, float* out);

}  // namespace crowdrl

#endif  // CROWDRL_COMMON_TENSOR_CODEC_H_
