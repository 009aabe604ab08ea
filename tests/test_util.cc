#include "tests/test_util.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include "gtest/gtest.h"
#include "google/protobuf/util/json_util.h"

namespace crowdrl::testing {
namespace {

// What the tests of this program made: temp dirs (of the running test, and
// of none) and the process groups of the children they started.
struct Leftovers {
  std::mutex mu;
  std::vector<std::string> test_dirs;
  std::vector<std::string> program_dirs;
  std::vector<pid_t> groups;
};

Leftovers& TheLeftovers() {
  static Leftovers* leftovers = new Leftovers();
  return *leftovers;
}

void KillGroup(pid_t group) {
  if (group > 0) ::kill(-group, SIGKILL);
}

void ForgetGroup(pid_t group) {
  Leftovers& l = TheLeftovers();
  std::lock_guard<std::mutex> lock(l.mu);
  l.groups.erase(std::remove(l.groups.begin(), l.groups.end(), group), l.groups.end());
}

// Removes the dirs, or keeps them (printing where) when `keep`.
void Dispose(const std::vector<std::string>& dirs, bool keep) {
  const char* keep_all = std::getenv("CROWDRL_KEEP_TEST_DIRS");
  keep = keep || (keep_all != nullptr && std::string(keep_all) == "1");
  for (const std::string& dir : dirs) {
    if (keep) {
      if (std::filesystem::exists(dir)) std::fprintf(stderr, "[  KEPT    ] %s\n", dir.c_str());
      continue;
    }
    std::error_code ignored;
    std::filesystem::remove_all(dir, ignored);
  }
}

// Ends every process group a test started and not yet ended, then removes
// (or keeps) its temp dirs. It runs after the fixture's destructor, so the
// fixture's own children are gone first.
class CleanupListener : public ::testing::EmptyTestEventListener {
 public:
  void OnTestEnd(const ::testing::TestInfo& info) override {
    Dispose(TakeAndKill(false), info.result()->Failed());
  }
  void OnTestProgramEnd(const ::testing::UnitTest& unit) override {
    Dispose(TakeAndKill(true), unit.Failed());
  }

 private:
  static std::vector<std::string> TakeAndKill(bool program) {
    Leftovers& l = TheLeftovers();
    std::lock_guard<std::mutex> lock(l.mu);
    for (pid_t group : l.groups) KillGroup(group);
    l.groups.clear();
    std::vector<std::string> dirs;
    dirs.swap(program ? l.program_dirs : l.test_dirs);
    return dirs;
  }
};

const bool kCleanupListenerInstalled = [] {
  ::testing::UnitTest::GetInstance()->listeners().Append(new CleanupListener());
  return true;
}();

// In a forked child before exec: its own process group, so that the test can
// end it together with everything it starts.
void BecomeGroupLeader() { ::setpgid(0, 0); }

// In the parent right after fork (either side may run first).
void AdoptGroup(pid_t pid) {
  ::setpgid(pid, pid);
  Leftovers& l = TheLeftovers();
  std::lock_guard<std::mutex> lock(l.mu);
  l.groups.push_back(pid);
}

}  // namespace

std::string SharedTestdata(const std::string& name) {
  return std::string(CROWDRL_SHARED_DIR) + "/testdata/" + name;
}

std::string SourcePath(const std::string& relative) {
  return std::string(CROWDRL_SOURCE_DIR) + "/" + relative;
}

std::string CrowdrlBinary() { return CROWDRL_BINARY; }

std::string ReadFileOrDie(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    ADD_FAILURE() << "cannot read " << path;
    return "";
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

std::string MakeTempDir(const std::string& name) {
  const char* base = std::getenv("TEST_TMPDIR");
  std::filesystem::path dir = std::filesystem::path(
      base != nullptr ? base : std::filesystem::temp_directory_path().string());
  dir /= "crowdrl_test_" + std::to_string(::getpid()) + "_" + name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  Leftovers& l = TheLeftovers();
  std::lock_guard<std::mutex> lock(l.mu);
  (::testing::UnitTest::GetInstance()->current_test_info() != nullptr ? l.test_dirs
                                                                      : l.program_dirs)
      .push_back(dir.string());
  return dir.string();
}

google::protobuf::Value ParseJsonOrDie(const std::string& json) {
  google::protobuf::Value value;
  const auto status = google::protobuf::util::JsonStringToMessage(json, &value);
  EXPECT_TRUE(status.ok()) << status.ToString() << " in: " << json.substr(0, 200);
  return value;
}

const google::protobuf::Value& Field(const google::protobuf::Value& v,
                                     const std::string& key) {
  static const google::protobuf::Value* missing = new google::protobuf::Value();
  const auto& fields = v.struct_value().fields();
  const auto it = fields.find(key);
  if (it == fields.end()) {
    ADD_FAILURE() << "missing JSON field " << key;
    return *missing;
  }
  return it->second;
}

namespace {

std::string ReadAll(int fd) {
  std::string out;
  char buf[65536];
  ssize_t n;
  while ((n = ::read(fd, buf, sizeof(buf))) > 0) out.append(buf, n);
  return out;
}

}  // namespace

CommandResult RunCrowdrl(const std::vector<std::string>& args, int timeout_s) {
  CommandResult result;
  const std::string dir = MakeTempDir("run");
  const std::string out_path = dir + "/stdout";
  const std::string err_path = dir + "/stderr";
  const pid_t pid = ::fork();
  if (pid == 0) {
    BecomeGroupLeader();
    const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(out, 1);
    ::dup2(err, 2);
    std::vector<std::string> argv_s = {CrowdrlBinary()};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  AdoptGroup(pid);
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(timeout_s);
  int status = 0;
  while (true) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (std::chrono::steady_clock::now() > deadline) {
      KillGroup(pid);
      ::waitpid(pid, &status, 0);
      ADD_FAILURE() << "crowdrl timed out after " << timeout_s << " s";
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  // Whatever it started and left running ends with the test (CleanupListener).
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  const int out_fd = ::open(out_path.c_str(), O_RDONLY);
  const int err_fd = ::open(err_path.c_str(), O_RDONLY);
  result.out = ReadAll(out_fd);
  result.err = ReadAll(err_fd);
  ::close(out_fd);
  ::close(err_fd);
  std::filesystem::remove_all(dir);
  return result;
}

std::unique_ptr<ChildProcess> ChildProcess::Start(const std::vector<std::string>& args,
                                                  const std::string& log_path) {
  std::vector<std::string> argv_s = {CrowdrlBinary()};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  return StartProgram(argv_s, log_path);
}

std::unique_ptr<ChildProcess> ChildProcess::StartProgram(const std::vector<std::string>& args,
                                                         const std::string& log_path) {
  std::vector<std::string> argv_s = args;
  const pid_t pid = ::fork();
  if (pid == 0) {
    BecomeGroupLeader();
    const int log = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    ::dup2(log, 1);
    ::dup2(log, 2);
    std::vector<char*> argv;
    for (std::string& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execvp(argv[0], argv.data());
    ::_exit(127);
  }
  AdoptGroup(pid);
  return std::unique_ptr<ChildProcess>(new ChildProcess(pid));
}

ChildProcess::~ChildProcess() {
  if (exit_.has_value()) return;  // what it started ends with the test
  // Still running: it and what it started go now.
  KillGroup(pid_);
  int status = 0;
  ::waitpid(pid_, &status, 0);
  ForgetGroup(pid_);
}

void ChildProcess::Signal(int sig) {
  if (!exit_.has_value()) ::kill(pid_, sig);
}

std::optional<int> ChildProcess::Wait(double timeout_s) {
  if (exit_.has_value()) return exit_;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000));
  while (true) {
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      exit_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      return exit_;
    }
    if (std::chrono::steady_clock::now() > deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

bool WaitFor(const std::function<bool()>& condition, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000));
  while (std::chrono::steady_clock::now() < deadline) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return condition();
}

int FreeLoopbackPort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t len = sizeof(addr);
  int port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0) {
    port = ntohs(addr.sin_port);
  }
  ::close(fd);
  return port;
}

std::optional<std::string> HttpGet(const std::string& address, const std::string& path,
                                   double timeout_s) {
  const size_t colon = address.rfind(':');
  if (colon == std::string::npos) return std::nullopt;
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  timeval tv{};
  tv.tv_sec = static_cast<long>(timeout_s);
  tv.tv_usec = static_cast<long>((timeout_s - tv.tv_sec) * 1e6);
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof(tv));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(std::stoi(address.substr(colon + 1))));
  if (::inet_pton(AF_INET, address.substr(0, colon).c_str(), &addr.sin_addr) != 1 ||
      ::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    ::close(fd);
    return std::nullopt;
  }
  const std::string request =
      "GET " + path + " HTTP/1.0\r\nHost: " + address + "\r\nConnection: close\r\n\r\n";
  if (::write(fd, request.data(), request.size()) != static_cast<ssize_t>(request.size())) {
    ::close(fd);
    return std::nullopt;
  }
  const std::string response = ReadAll(fd);
  ::close(fd);
  const size_t body = response.find("\r\n\r\n");
  if (response.rfind("HTTP/1.", 0) != 0 || response.find(" 200 ") > 12 ||
      body == std::string::npos) {
    return std::nullopt;
  }
  return response.substr(body + 4);
}

int RunProgram(const std::vector<std::string>& argv_in, const std::string& input,
               std::string* output, int timeout_s) {
  const std::string dir = MakeTempDir("program");
  const std::string in_path = dir + "/stdin", out_path = dir + "/out";
  {
    std::ofstream in(in_path, std::ios::binary);
    in << input;
  }
  const pid_t pid = ::fork();
  if (pid == 0) {
    BecomeGroupLeader();
    const int in = ::open(in_path.c_str(), O_RDONLY);
    const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(in, 0);
    ::dup2(out, 1);
    ::dup2(out, 2);
    std::vector<std::string> copy = argv_in;
    std::vector<char*> argv;
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execvp(argv[0], argv.data());
    ::_exit(127);
  }
  AdoptGroup(pid);
  ChildProcess child(pid);
  const std::optional<int> code = child.Wait(timeout_s);
  if (output != nullptr) *output = ReadFileOrDie(out_path);
  std::filesystem::remove_all(dir);
  return code.value_or(-1);
}

}  // namespace crowdrl::testing
