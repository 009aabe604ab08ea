// The test helpers' promise that a test leaves nothing behind: its temp dirs
// go when it passes (and stay, printed, when it fails), and the processes it
// started end with it, children included.
#include "tests/test_util.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "gtest/gtest.h"

namespace crowdrl::testing {
namespace {

// The file's contents; "" while it does not exist.
std::string ReadIfThere(const std::string& path) {
  std::ifstream in(path);
  std::string s;
  std::getline(in, s);
  return s;
}

// Run only as a child of the tests below (CROWDRL_TEST_UTIL_HELPER=PATH and
// CROWDRL_TEST_UTIL_MODE=pass|fail|orphan): makes a temp dir and writes its
// path to PATH, then passes or fails; "orphan" also starts a process that
// starts another and exits, and writes that grandchild's pid to PATH.pid.
TEST(TestUtilHelper, MakesADirAndPassesOrFails) {
  const char* path = std::getenv("CROWDRL_TEST_UTIL_HELPER");
  const char* mode_env = std::getenv("CROWDRL_TEST_UTIL_MODE");
  if (path == nullptr || mode_env == nullptr) GTEST_SKIP() << "a helper of TestUtilTest";
  const std::string mode = mode_env;
  const std::string dir = MakeTempDir("helper");
  std::ofstream(dir + "/a_file") << "x";
  std::ofstream(path) << dir;
  if (mode == "orphan") {
    const std::string pid_file = std::string(path) + ".pid";
    auto child = ChildProcess::StartProgram({"sh", "-c", "sleep 300 & echo $! > " + pid_file},
                                            dir + "/log");
    ASSERT_TRUE(child->Wait(10).has_value());
    ASSERT_FALSE(ReadIfThere(pid_file).empty());
  }
  if (mode == "fail") ADD_FAILURE() << "failing on purpose";
}

// Runs this binary's helper test in a child process; the dir it made.
std::string RunHelper(const std::string& name, const std::string& mode, std::string* output,
                      std::string* record_path = nullptr) {
  const std::string record = MakeTempDir(name) + "/dir.txt";
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  const int code = RunProgram({"env", "CROWDRL_TEST_UTIL_HELPER=" + record,
                               "CROWDRL_TEST_UTIL_MODE=" + mode, self,
                               "--gtest_filter=TestUtilHelper.MakesADirAndPassesOrFails"},
                              "", output);
  EXPECT_EQ(code, mode == "fail" ? 1 : 0) << *output;
  if (record_path != nullptr) *record_path = record;
  return ReadFileOrDie(record);
}

TEST(TestUtilTest, ATempDirIsRemovedWhenItsTestPasses) {
  std::string output;
  const std::string dir = RunHelper("passing", "pass", &output);
  ASSERT_FALSE(dir.empty());
  EXPECT_FALSE(std::filesystem::exists(dir)) << output;
}

TEST(TestUtilTest, ATempDirIsKeptAndPrintedWhenItsTestFails) {
  std::string output;
  const std::string dir = RunHelper("failing", "fail", &output);
  ASSERT_FALSE(dir.empty());
  EXPECT_TRUE(std::filesystem::exists(dir + "/a_file"));
  EXPECT_NE(output.find("KEPT"), std::string::npos) << output;
  EXPECT_NE(output.find(dir), std::string::npos) << output;
  std::filesystem::remove_all(dir);
}

bool Gone(pid_t pid) {
  if (::kill(pid, 0) != 0) return errno == ESRCH;
  // Still there as a zombie waiting for init to reap it counts as gone.
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string pid_field, comm, state;
  stat >> pid_field >> comm >> state;
  return state == "Z" || state == "X";
}

TEST(TestUtilTest, EndingAChildProcessEndsWhatItStarted) {
  const std::string dir = MakeTempDir("group");
  const std::string pid_file = dir + "/grandchild.pid";
  auto child = ChildProcess::StartProgram(
      {"sh", "-c", "sleep 300 & echo $! > " + pid_file + "; wait"}, dir + "/log");
  ASSERT_TRUE(WaitFor([&] { return !ReadIfThere(pid_file).empty(); }, 10));
  const pid_t grandchild = std::stoi(ReadIfThere(pid_file));
  ASSERT_FALSE(Gone(grandchild));
  child.reset();
  EXPECT_TRUE(WaitFor([&] { return Gone(grandchild); }, 10))
      << "the child's own child " << grandchild << " outlived it";
}

// A process that a test's child started and left behind is ended with the
// test, even when the test watched that child exit.
TEST(TestUtilTest, WhatAnEndedChildLeftBehindEndsWithTheTest) {
  std::string output, record;
  RunHelper("orphan", "orphan", &output, &record);
  const std::string pid_text = ReadIfThere(record + ".pid");
  ASSERT_FALSE(pid_text.empty()) << output;
  const pid_t grandchild = std::stoi(pid_text);
  EXPECT_TRUE(WaitFor([&] { return Gone(grandchild); }, 10))
      << "process " << grandchild << " outlived the test that started its parent";
  if (!Gone(grandchild)) ::kill(grandchild, SIGKILL);
}

}  // namespace
}  // namespace crowdrl::testing
