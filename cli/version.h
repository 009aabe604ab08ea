// `crowdrl --version`: the release, the commit it was built from and the
// versions of the main libraries it was compiled against, for bug reports and
// for telling images apart.
#ifndef CROWDRL_CLI_VERSION_H_
#define CROWDRL_CLI_VERSION_H_

#include <string>

namespace crowdrl::cli {

// Two lines, e.g. "crowdrl 0.1.0 (5f12bca)\n"
// "LibTorch 1.13.0, gRPC 1.51.1, Protobuf 3.21.12\n".
std::string VersionText();

}  // namespace crowdrl::cli

#endif  // CROWDRL_CLI_VERSION_H_
