#include "cli/version.h"

#include <grpcpp/version_info.h>
#include <torch/version.h>

#include "absl/strings/str_cat.h"
#include "google/protobuf/stubs/common.h"

namespace crowdrl::cli {

// git_describe.cc, generated at build time by cli/git_describe.cmake.
extern const char kGitDescribe[];

std::string VersionText() {
  return absl::StrCat("crowdrl ", CROWDRL_VERSION, " (", kGitDescribe, ")\n", "LibTorch ",
                      TORCH_VERSION, ", gRPC ", GRPC_CPP_VERSION_STRING, ", Protobuf ",
                      google::protobuf::internal::VersionString(GOOGLE_PROTOBUF_VERSION), "\n");
}

}  // namespace crowdrl::cli
