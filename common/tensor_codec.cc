#include "common/tensor_codec.h"

#include <cmath>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace crowdrl {
namespace {

std::string ShapeText(absl::Span<const int64_t> shape) {
  return absl::StrCat("[", absl::StrJoin(shape, ", "), "]");
}

}  // namespace

void EncodeFloatTensor(const float* data, absl::Span<const int64_t> shape, v1::Tensor* out) {
  int64_t n = 1;
  out->Clear();
  out->set_dtype(v1::Tensor::DTYPE_FLOAT32);
  for (int64_t d : shape) {
    out->add_shape(d);
    n *= d;
  }
  out->mutable_data()->assign(reinterpret_cast<const char*>(data),
                              static_cast<size_t>(n) * sizeof(float));
}

absl::Status CheckFloatTensor(const v1::Tensor& t, absl::Span<const int64_t> shape,
                              absl::string_view name) {
  if (t.dtype() != v1::Tensor::DTYPE_FLOAT32) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": dtype ", v1::Tensor::DType_Name(t.dtype()), ", expected DTYPE_FLOAT32"));
  }
  const absl::Span<const int64_t> got(t.shape().data(), t.shape().size());
  if (got != shape) {
    return absl::InvalidArgumentError(absl::StrCat(name, ": shape ", ShapeText(got),
                                                   ", expected ", ShapeText(shape)));
  }
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  if (t.data().size() != static_cast<size_t>(n) * sizeof(float)) {
    return absl::InvalidArgumentError(absl::StrCat(name, ": ", t.data().size(),
                                                   " bytes, expected ", n * sizeof(float),
                                                   " for shape ", ShapeText(shape)));
  }
  const char* bytes = t.data().data();
  for (int64_t i = 0; i < n; ++i) {
    float v;
    std::memcpy(&v, bytes + i * sizeof(float), sizeof(float));
    if (!std::isfinite(v)) {
      return absl::InvalidArgumentError(
          absl::StrCat(name, ": element ", i, " is not finite (", v, ")"));
    }
  }
  return absl::OkStatus();
}

std::vector<float> DecodeFloats(const v1::Tensor& t) {
  std::vector<float> out(t.data().size() / sizeof(float));
  CopyFloats(t, out.data());
  return out;
}

void CopyFloats(const v1::Tensor& t, float* out) {
  std::memcpy(out, t.data().data(), t.data().size() / sizeof(float) * sizeof(float));
}

}  // namespace crowdrl
