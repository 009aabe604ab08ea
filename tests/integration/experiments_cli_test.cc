// crowdrl grid / report / render as real processes: a grid killed mid-run
// picks up where it stopped (finished cells skipped, the interrupted cell
// resumed from its checkpoint, nothing trained twice), --cell runs one
// cell, a directory holding another grid is refused, and the pictures and
// reports of real runs are valid files.
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "gtest/gtest.h"
#include "tests/experiments/xml_check.h"
#include "tests/test_util.h"

namespace crowdrl::testing {
namespace {

namespace fs = std::filesystem;

// Two cells of 10 updates (4,800 env steps) at 3 humans, a checkpoint after
// every update, 5 evaluation cases.
std::vector<std::string> GridArgs(const std::string& out) {
  return {"grid",
          "--param=reward.adaptive.sigma=2,8",
          "--set", "reward.kind=adaptive",
          "--set", "ppo.total_env_steps=4800",
          "--set", "checkpoint.every_updates=1",
          "--set", "env.human_num=3",
          "--cases=5",
          "--out=" + out};
}

const char* kCell0 = "000-sigma=2-seed=0";
const char* kCell1 = "001-sigma=8-seed=0";

bool HasCheckpoint(const std::string& cell_dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(cell_dir + "/checkpoints", ec)) {
    if (absl::EndsWith(e.path().string(), ".pt")) return true;
  }
  return false;
}

// True when nobody holds the cell's lock (the grid and its children exited).
bool Unlocked(const std::string& lock_path) {
  const int fd = open(lock_path.c_str(), O_RDWR);
  if (fd < 0) return true;
  const bool free = flock(fd, LOCK_EX | LOCK_NB) == 0;
  close(fd);
  return free;
}

int CountLines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

TEST(GridCliTest, KilledGridPicksUpWhereItStopped) {
  const std::string out = MakeTempDir("grid_resume") + "/grid";
  const std::string cells = out + "/cells/";
  {
    auto grid = ChildProcess::Start(GridArgs(out), out + ".log");
    ASSERT_TRUE(WaitFor([&] { return fs::exists(cells + kCell0 + "/cell.json"); }, 120))
        << ReadFileOrDie(out + ".log");
    ASSERT_TRUE(WaitFor([&] { return HasCheckpoint(cells + kCell1); }, 60))
        << ReadFileOrDie(out + ".log");
    ASSERT_FALSE(fs::exists(cells + kCell1 + "/cell.json"));
    grid->Signal(SIGKILL);
    ASSERT_TRUE(grid->Wait(10).has_value());
  }
  // The cell's training child got SIGHUP from the kernel when the grid died;
  // it checkpoints, stops its actors and exits, releasing its run directory.
  ASSERT_TRUE(WaitFor([&] { return Unlocked(cells + kCell1 + "/learner.lock"); }, 60));
  EXPECT_NE(ReadFileOrDie(cells + kCell1 + "/grid.log").find("stop requested (signal 1)"),
            std::string::npos)
      << ReadFileOrDie(cells + kCell1 + "/grid.log");
  const std::string cell0_before = ReadFileOrDie(cells + kCell0 + "/cell.json");
  ASSERT_FALSE(fs::exists(cells + kCell1 + "/cell.json"));

  const CommandResult again = RunCrowdrl(GridArgs(out), 180);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.err.find("1 done, 1 partial, 0 trained, 0 new; running 1"), std::string::npos)
      << again.err;
  EXPECT_NE(again.err.find("resuming from its newest checkpoint"), std::string::npos) << again.err;
  // Cell 0 was not run again; cell 1 finished with exactly its 10 updates.
  EXPECT_EQ(ReadFileOrDie(cells + kCell0 + "/cell.json"), cell0_before);
  ASSERT_TRUE(fs::exists(cells + kCell1 + "/cell.json"));
  EXPECT_EQ(CountLines(ReadFileOrDie(cells + kCell1 + "/curves.csv")), 1 + 10);
  const std::string md = ReadFileOrDie(out + "/grid.md");
  EXPECT_NE(md.find("2 of 2 cells finished"), std::string::npos) << md;
  EXPECT_NE(again.out.find("| sigma | humans | seeds |"), std::string::npos) << again.out;
  EXPECT_EQ(CheckXml(ReadFileOrDie(out + "/heatmap_sr.svg")), "");

  // Everything done: a third run trains nothing.
  const CommandResult third = RunCrowdrl(GridArgs(out), 60);
  ASSERT_EQ(third.exit_code, 0) << third.err;
  EXPECT_NE(third.err.find("2 done, 0 partial, 0 trained, 0 new; running 0"), std::string::npos)
      << third.err;

  // Another grid in the same directory is refused.
  std::vector<std::string> other = GridArgs(out);
  other[1] = "--param=reward.adaptive.sigma=2,6";
  const CommandResult refused = RunCrowdrl(other, 60);
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find("holds a different grid"), std::string::npos) << refused.err;

  // A report of the grid: Table 3 is not its shape (one parameter), the
  // generic table and the heatmaps are there.
  const std::string report = MakeTempDir("grid_report") + "/report.md";
  const CommandResult rep = RunCrowdrl({"report", "--runs=" + out, "--out=" + report}, 60);
  ASSERT_EQ(rep.exit_code, 0) << rep.err;
  const std::string text = ReadFileOrDie(report);
  EXPECT_NE(text.find("2 of 2 cells finished"), std::string::npos) << text;
  EXPECT_NE(text.find("report_files/grid_heatmap_sr.svg"), std::string::npos) << text;
}

TEST(GridCliTest, CellFlagRunsOnlyThatCellAndBadFlagsAreRefused) {
  const std::string out = MakeTempDir("grid_cell") + "/grid";
  std::vector<std::string> args = GridArgs(out);
  args[3] = "ppo.total_env_steps=960";
  args.push_back("--cell=1");
  const CommandResult one = RunCrowdrl(args, 120);
  ASSERT_EQ(one.exit_code, 0) << one.err;
  EXPECT_FALSE(fs::exists(out + "/cells/" + kCell0));
  EXPECT_TRUE(fs::exists(out + "/cells/" + std::string(kCell1) + "/cell.json"));
  EXPECT_NE(ReadFileOrDie(out + "/grid.md").find("1 of 2 cells finished"), std::string::npos);

  for (const std::vector<std::string>& bad : std::vector<std::vector<std::string>>{
           {"grid", "--out=" + out + "2"},                                   // no --param
           {"grid", "--param=env.human_num=3,5"},                            // no --out
           {"grid", "--param=env.human_num=3,3", "--out=" + out + "2"},      // repeated value
           {"grid", "--param=env.human_num=3,-1", "--out=" + out + "2"},     // invalid cell
           {"grid", "--param=env.human_num=3", "--cell=1", "--out=" + out + "2"},
           {"grid", "--param=env.human_num=3", "--actors=3", "--out=" + out + "2"},
           {"eval", "--param=env.human_num=3"}}) {
    const CommandResult r = RunCrowdrl(bad, 30);
    EXPECT_EQ(r.exit_code, 2) << absl::StrJoin(bad, " ") << "\n" << r.err;
  }
  EXPECT_FALSE(fs::exists(out + "2"));
}

TEST(RenderCliTest, EpisodesAndRiskFieldsAreValidSvg) {
  const std::string dir = MakeTempDir("render");
  const CommandResult ep = RunCrowdrl(
      {"render", "episode", "--humans=5", "--seed=1430", "--out=" + dir + "/ep.svg"}, 60);
  ASSERT_EQ(ep.exit_code, 0) << ep.err;
  const std::string svg = ReadFileOrDie(dir + "/ep.svg");
  EXPECT_EQ(CheckXml(svg), "");
  EXPECT_NE(svg.find("<animate"), std::string::npos);
  EXPECT_NE(svg.find("seed 1430, 5 humans"), std::string::npos);
  const CommandResult still = RunCrowdrl({"render", "episode", "--animate=false",
                                          "--robot_policy=goal", "--out=" + dir + "/still.svg"},
                                         60);
  ASSERT_EQ(still.exit_code, 0) << still.err;
  EXPECT_EQ(CheckXml(ReadFileOrDie(dir + "/still.svg")), "");
  EXPECT_EQ(ReadFileOrDie(dir + "/still.svg").find("<animate"), std::string::npos);
  const CommandResult risk = RunCrowdrl(
      {"render", "risk", "--sigmas=2,8", "--step=10", "--out=" + dir + "/risk.svg"}, 60);
  ASSERT_EQ(risk.exit_code, 0) << risk.err;
  EXPECT_EQ(CheckXml(ReadFileOrDie(dir + "/risk.svg")), "");
  EXPECT_NE(ReadFileOrDie(dir + "/risk.svg").find("sigma = 8"), std::string::npos);

  for (const std::vector<std::string>& bad : std::vector<std::vector<std::string>>{
           {"render", "episode", "--out=" + dir + "/x.png"},
           {"render", "episode"},
           {"render", "episode", "--robot_policy=fly", "--out=" + dir + "/x.svg"},
           {"render", "episode", "--checkpoint=" + dir + "/missing.pt", "--out=" + dir + "/x.svg"},
           {"render", "risk", "--sigmas=0", "--out=" + dir + "/x.svg"},
           {"render", "risk", "--step=100000", "--out=" + dir + "/x.svg"},
           {"report", "--runs=" + dir + "/nothing", "--out=" + dir + "/r.md"},
           {"report", "--runs=" + dir, "--format=pdf", "--out=" + dir + "/r.pdf"}}) {
    const CommandResult r = RunCrowdrl(bad, 30);
    EXPECT_NE(r.exit_code, 0) << absl::StrJoin(bad, " ");
    EXPECT_NE(r.err.find("error"), std::string::npos) << absl::StrJoin(bad, " ");
  }
  EXPECT_FALSE(fs::exists(dir + "/x.svg"));
}

}  // namespace
}  // namespace crowdrl::testing
