// The run directory's files (learner/run_directory.h) against hand-written
// contents: the curves row format, what a new and a resumed run keep, the
// state file, best.json, and the lock.
#include "learner/run_directory.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "gtest/gtest.h"
#include "tests/test_util.h"

namespace crowdrl::learner {
namespace {

void Write(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

TEST(RunDirectoryTest, ACurveLineHasEveryColumnOfTheHeader) {
  CurveRow row;
  row.update = 3;
  row.policy_version = 4;
  row.env_steps = 1440;
  row.wall_time_s = 2.5;
  row.stats.policy_loss = std::numeric_limits<double>::quiet_NaN();
  row.stats.value_loss = std::numeric_limits<double>::infinity();
  row.stats.entropy = -std::numeric_limits<double>::infinity();
  row.stats.lr = 1e-4;
  row.chunks = 2;
  row.episodes = 4;
  row.mean_return = 1.5;
  row.success_rate = 0.25;
  row.collision_rate = 0.5;
  row.timeout_rate = 0.25;
  row.dropped_chunks = 7;
  EXPECT_EQ(RunDirectory::CurveLine(row),
            "3,4,1440,2.5,0,nan,inf,-inf,0,0,0,0,0.0001,0,2,0,4,1.5,0.25,0.5,0.25,7\n");
  const std::string header = RunDirectory::CurvesHeader();
  EXPECT_EQ(std::count(header.begin(), header.end(), ','), 21);
  row.episodes = 0;  // no episode finished: the episode columns are empty
  EXPECT_EQ(RunDirectory::CurveLine(row), "3,4,1440,2.5,0,nan,inf,-inf,0,0,0,0,0.0001,0,2,0,0,,,,,7\n");
}

TEST(RunDirectoryTest, ANewRunStartsItsFilesAfresh) {
  RunDirectory dir(testing::MakeTempDir("run_dir_fresh"));
  ASSERT_TRUE(dir.Acquire().ok());
  Write(dir.best_weights(), "stale");
  Write(dir.best_info(), "{}");
  Write(dir.validation(), "old\n");
  ASSERT_TRUE(dir.StartFresh(nullptr).ok());
  EXPECT_FALSE(std::filesystem::exists(dir.best_weights()));
  EXPECT_FALSE(std::filesystem::exists(dir.best_info()));
  EXPECT_FALSE(std::filesystem::exists(dir.validation()));
  EXPECT_EQ(testing::ReadFileOrDie(dir.curves()), std::string(RunDirectory::CurvesHeader()) + "\n");
  ASSERT_TRUE(dir.StartFresh("update,x").ok());
  EXPECT_EQ(testing::ReadFileOrDie(dir.validation()), "update,x\n");
}

TEST(RunDirectoryTest, AResumedRunKeepsTheRowsUpToItsCheckpoint) {
  RunDirectory dir(testing::MakeTempDir("run_dir_truncate"));
  ASSERT_TRUE(dir.Acquire().ok());
  Write(dir.curves(), "header\n1,a\n2,b\n3,c\n10,d\n");
  Write(dir.validation(), "vheader\n2,x\n4,y\n");
  ASSERT_TRUE(dir.TruncateTo(2, "update,v").ok());
  // The header is rewritten as this version writes it; rows up to update 2 stay.
  EXPECT_EQ(testing::ReadFileOrDie(dir.curves()),
            std::string(RunDirectory::CurvesHeader()) + "\n1,a\n2,b\n");
  EXPECT_EQ(testing::ReadFileOrDie(dir.validation()), "update,v\n2,x\n");
}

TEST(RunDirectoryTest, StateRoundTripsAndABrokenFileIsNamed) {
  RunDirectory dir(testing::MakeTempDir("run_dir_state"));
  ASSERT_TRUE(dir.Acquire().ok());
  absl::StatusOr<PersistedState> none = dir.ReadState();
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->version_high, -1);
  ASSERT_TRUE(dir.WriteState(PersistedState{41, 7}).ok());
  EXPECT_EQ(testing::ReadFileOrDie(dir.state()), "policy_version_high 41\nleases_issued 7\n");
  absl::StatusOr<PersistedState> back = dir.ReadState();
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->version_high, 41);
  EXPECT_EQ(back->leases_issued, 7u);
  Write(dir.state(), "policy_version_high forty\n");
  const absl::Status broken = dir.ReadState().status();
  EXPECT_EQ(broken.code(), absl::StatusCode::kDataLoss);
  EXPECT_NE(broken.message().find("learner_state.txt"), std::string::npos) << broken;
}

TEST(RunDirectoryTest, BestInfoNeedsBestWeightsAndAScoreOfItsKind) {
  RunDirectory dir(testing::MakeTempDir("run_dir_best"));
  ASSERT_TRUE(dir.Acquire().ok());
  Write(dir.best_info(), R"({"update": 5, "selected_by": "validation",
      "validation_success_rate": 0.8, "validation_mean_return": 12.5})");
  EXPECT_TRUE(absl::IsNotFound(dir.ReadBestInfo().status())) << "no best.pt beside it";
  Write(dir.best_weights(), "weights");
  absl::StatusOr<BestInfo> by_validation = dir.ReadBestInfo();
  ASSERT_TRUE(by_validation.ok()) << by_validation.status();
  EXPECT_EQ(by_validation->update, 5);
  ASSERT_TRUE(by_validation->validation.has_value());
  EXPECT_DOUBLE_EQ(by_validation->validation->success_rate, 0.8);
  EXPECT_FALSE(by_validation->mean_return.has_value());

  Write(dir.best_info(), R"({"update": 9, "selected_by": "training_return",
      "mean_return": -3.0})");
  absl::StatusOr<BestInfo> by_return = dir.ReadBestInfo();
  ASSERT_TRUE(by_return.ok());
  EXPECT_DOUBLE_EQ(*by_return->mean_return, -3.0);

  Write(dir.best_info(), R"({"update": 9, "selected_by": "validation",
      "mean_return": -3.0})");
  EXPECT_EQ(dir.ReadBestInfo().status().code(), absl::StatusCode::kDataLoss);
  Write(dir.best_info(), R"({"selected_by": "training_return", "mean_return": -3.0})");
  EXPECT_EQ(dir.ReadBestInfo().status().code(), absl::StatusCode::kDataLoss) << "no update";
  Write(dir.best_info(), "not json");
  EXPECT_EQ(dir.ReadBestInfo().status().code(), absl::StatusCode::kDataLoss);

  // What the learner writes reads back.
  v1::BestCheckpointInfo info;
  info.set_update(12);
  info.set_env_steps(5760);
  info.set_selected_by("validation");
  info.set_validation_success_rate(0.5);
  info.set_validation_mean_return(1.5);
  ASSERT_TRUE(dir.WriteBestInfo(info).ok());
  absl::StatusOr<BestInfo> written = dir.ReadBestInfo();
  ASSERT_TRUE(written.ok()) << written.status();
  EXPECT_EQ(written->update, 12);
  EXPECT_DOUBLE_EQ(written->validation->mean_return, 1.5);
}

TEST(RunDirectoryTest, OneLearnerAtATime) {
  const std::string root = testing::MakeTempDir("run_dir_lock");
  RunDirectory first(root);
  ASSERT_TRUE(first.Acquire().ok());
  EXPECT_TRUE(std::filesystem::is_directory(first.checkpoints()));
  RunDirectory second(root);
  const absl::Status refused = second.Acquire();
  EXPECT_EQ(refused.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(refused.message().find("in use by another learner"), std::string::npos) << refused;
}

}  // namespace
}  // namespace crowdrl::learner
