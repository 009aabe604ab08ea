// Helpers shared by the test suites: paths, files, JSON, running the binary.
#ifndef CROWDRL_TESTS_TEST_UTIL_H_
#define CROWDRL_TESTS_TEST_UTIL_H_

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "google/protobuf/struct.pb.h"

namespace crowdrl::testing {

// ../shared/testdata/<name> of the source tree (CROWDRL_SHARED_DIR).
std::string SharedTestdata(const std::string& name);
// <source root>/<relative>.
std::string SourcePath(const std::string& relative);
// The crowdrl binary under test.
std::string CrowdrlBinary();
std::string ReadFileOrDie(const std::string& path);
// A fresh empty directory under the test's temp dir ($TEST_TMPDIR or the
// system's). It is removed when the test that made it passes (made outside a
// test: when the whole program passes) and kept, its path printed, when it
// fails; CROWDRL_KEEP_TEST_DIRS=1 keeps every one.
std::string MakeTempDir(const std::string& name);

google::protobuf::Value ParseJsonOrDie(const std::string& json);
const google::protobuf::Value& Field(const google::protobuf::Value& v,
                                     const std::string& key);

struct CommandResult {
  int exit_code = -1;
  std::string out;  // standard output
  std::string err;  // standard error
};
// Runs `crowdrl` with the arguments (no shell), bounded by timeout_s.
CommandResult RunCrowdrl(const std::vector<std::string>& args,
                         int timeout_s = 120);

// A crowdrl process running in the background (stdout + stderr to a log
// file), in a process group of its own. The destructor of a handle whose
// process still runs kills the group (the process and whatever it started);
// the end of the test kills every group its children led, so no test leaves
// processes behind, while a test that ends a process itself can still watch
// what that process started.
class ChildProcess {
 public:
  static std::unique_ptr<ChildProcess> Start(const std::vector<std::string>& args,
                                             const std::string& log_path);
  // Any program (argv[0] looked up in PATH).
  static std::unique_ptr<ChildProcess> StartProgram(const std::vector<std::string>& argv,
                                                    const std::string& log_path);
  // Adopts a child process started by the caller.
  explicit ChildProcess(int pid) : pid_(pid) {}
  ~ChildProcess();
  int pid() const { return pid_; }
  void Signal(int sig);
  // The exit code (or 128 + signal) once it ends; nullopt after timeout_s.
  std::optional<int> Wait(double timeout_s);

 private:
  int pid_;
  std::optional<int> exit_;
};

// Polls `condition` every 50 ms for up to timeout_s.
bool WaitFor(const std::function<bool()>& condition, double timeout_s);
// A TCP port on 127.0.0.1 that was free a moment ago.
int FreeLoopbackPort();

// HTTP/1.0 GET of http://<address><path> (address = HOST:PORT); the body, or
// nullopt when the server does not answer 200 within timeout_s.
std::optional<std::string> HttpGet(const std::string& address, const std::string& path,
                                   double timeout_s = 5);
// Runs a program (looked up in PATH) with `input` on standard input; returns
// its exit code, with standard output and error in *output.
int RunProgram(const std::vector<std::string>& argv, const std::string& input,
               std::string* output, int timeout_s = 60);

}  // namespace crowdrl::testing

#define CROWDRL_EXPECT_OK(expr)                                  \
  do {                                                           \
    const absl::Status crowdrl_s_ = (expr);                      \
    EXPECT_TRUE(crowdrl_s_.ok()) << crowdrl_s_.ToString();       \
  } while (false)
#define CROWDRL_ASSERT_OK(expr)                                  \
  do {                                                           \
    const absl::Status crowdrl_s_ = (expr);                      \
    ASSERT_TRUE(crowdrl_s_.ok()) << crowdrl_s_.ToString();       \
  } while (false)

#endif  // CROWDRL_TESTS_TEST_UTIL_H_
