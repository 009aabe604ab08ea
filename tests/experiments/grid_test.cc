// Grid expansion, cell naming, resume decisions and the aggregate tables.
#include "experiments/grid.h"

#include <cmath>
#include <filesystem>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "tests/experiments/fixtures.h"
#include "tests/experiments/xml_check.h"
#include "tests/test_util.h"

namespace crowdrl::experiments {
namespace {

using ::crowdrl::testing::FixtureEvalJson;
using ::crowdrl::testing::FixtureEvalRow;
using ::crowdrl::testing::WriteOrDie;

TEST(GridParamTest, ParsesPathAndValues) {
  const auto p = ParseGridParam("reward.adaptive.sigma=2, 6,8,10");
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ(p->path, "reward.adaptive.sigma");
  EXPECT_EQ(p->values, (std::vector<std::string>{"2", "6", "8", "10"}));
}

TEST(GridParamTest, RejectsMalformedFlags) {
  for (const char* bad : {"reward.adaptive.sigma", "=1,2", "a b=1", "x=1,,2", "x=1,1", "x=",
                          "seed=1,2"}) {
    SCOPED_TRACE(bad);
    const auto p = ParseGridParam(bad);
    ASSERT_FALSE(p.ok());
    EXPECT_EQ(p.status().code(), absl::StatusCode::kInvalidArgument);
  }
}

std::vector<GridParam> SigmaLambda() {
  return {{"reward.adaptive.sigma", {"2", "6", "8", "10"}},
          {"reward.adaptive.decay_rate", {"0.005", "0.05", "0.1", "0.2"}}};
}

TEST(ExpandGridTest, CartesianProductFirstParameterSlowestSeedFastest) {
  const auto cells = ExpandGrid(SigmaLambda(), 3, 7);
  ASSERT_TRUE(cells.ok()) << cells.status();
  ASSERT_EQ(cells->size(), 48u);  // the paper's 16 x 3 seeds
  for (size_t i = 0; i < cells->size(); ++i) EXPECT_EQ((*cells)[i].index, static_cast<int>(i));
  const GridCell& c = (*cells)[0];
  EXPECT_EQ(c.assignments[0].second, "2");
  EXPECT_EQ(c.assignments[1].second, "0.005");
  EXPECT_EQ(c.seed, 7u);
  EXPECT_EQ((*cells)[1].seed, 8u);
  EXPECT_EQ((*cells)[2].seed, 9u);
  EXPECT_EQ((*cells)[3].assignments[1].second, "0.05");  // next lambda after 3 seeds
  EXPECT_EQ((*cells)[12].assignments[0].second, "6");    // next sigma after 4 lambdas x 3
  EXPECT_EQ((*cells)[47].assignments[0].second, "10");
  EXPECT_EQ((*cells)[47].assignments[1].second, "0.2");
  EXPECT_EQ((*cells)[47].seed, 9u);
  EXPECT_EQ((*cells)[5].DirName(), "005-sigma=2-decay_rate=0.05-seed=9");
  EXPECT_EQ((*cells)[5].GroupKey(), "sigma=2 decay_rate=0.05");
  EXPECT_EQ((*cells)[5].Overrides(),
            (std::vector<std::string>{"reward.adaptive.sigma=2", "reward.adaptive.decay_rate=0.05",
                                      "seed=9"}));
}

TEST(ExpandGridTest, RejectsRepeatedPathsBadSeedsAndHugeGrids) {
  EXPECT_FALSE(ExpandGrid({{"a", {"1"}}, {"a", {"2"}}}, 1, 0).ok());
  EXPECT_FALSE(ExpandGrid(SigmaLambda(), 0, 0).ok());
  EXPECT_FALSE(ExpandGrid(SigmaLambda(), 101, 0).ok());
  std::vector<std::string> many;
  for (int i = 0; i < 101; ++i) many.push_back(absl::StrCat(i));
  EXPECT_FALSE(ExpandGrid({{"a", many}, {"b", many}}, 1, 0).ok());
}

TEST(InspectCellTest, StatesFollowTheFiles) {
  const std::string dir = crowdrl::testing::MakeTempDir("inspect_cell");
  EXPECT_EQ(InspectCell(dir, 960), CellState::kNew);
  WriteOrDie(dir + "/curves.csv", "update\n");  // a start without a checkpoint
  EXPECT_EQ(InspectCell(dir, 960), CellState::kNew);
  std::filesystem::create_directories(dir + "/checkpoints");
  WriteOrDie(dir + "/checkpoints/ckpt-000000001.pt", "x");
  EXPECT_EQ(InspectCell(dir, 960), CellState::kPartial);
  // Stopped by a signal: "ok" but short of the budget.
  WriteOrDie(dir + "/summary.json", "{\"status\": \"ok\", \"env_steps\": 480}");
  EXPECT_EQ(InspectCell(dir, 960), CellState::kPartial);
  WriteOrDie(dir + "/summary.json", "{\"status\": \"INTERNAL: disk full\", \"env_steps\": 960}");
  EXPECT_EQ(InspectCell(dir, 960), CellState::kPartial);
  WriteOrDie(dir + "/summary.json", "{\"status\": \"ok\", \"env_steps\": 960}");
  EXPECT_EQ(InspectCell(dir, 960), CellState::kTrained);
  WriteOrDie(dir + "/cell.json", "{}");
  EXPECT_EQ(InspectCell(dir, 960), CellState::kDone);
}

TEST(GridDescriptionTest, RoundTrips) {
  const std::string text = GridDescription(SigmaLambda(), 3, 11, "seed: 11\nenv {\n}\n");
  const auto spec = ParseGridDescription(text, "grid.txt");
  ASSERT_TRUE(spec.ok()) << spec.status();
  ASSERT_EQ(spec->params.size(), 2u);
  EXPECT_EQ(spec->params[1].path, "reward.adaptive.decay_rate");
  EXPECT_EQ(spec->params[1].values, SigmaLambda()[1].values);
  EXPECT_EQ(spec->seeds, 3);
  EXPECT_EQ(spec->base_seed, 11u);
  EXPECT_FALSE(ParseGridDescription("seed: 1\n", "x").ok());
}

TEST(GridResultsTest, MeanAndSampleStdOverSeedsMissingCellsShowAsDash) {
  const std::string out = crowdrl::testing::MakeTempDir("grid_results");
  const std::vector<GridParam> params = {{"reward.adaptive.sigma", {"2", "8"}},
                                         {"reward.adaptive.decay_rate", {"0.1"}}};
  const auto cells = ExpandGrid(params, 2, 0);
  ASSERT_TRUE(cells.ok());
  // sigma=2: seeds with SR 0.6 and 0.8 (mean 70 %, sample std 14.1 %);
  // sigma=8: one of its two seeds finished (SR 0.9), the other has no cell.json.
  const double srs[] = {0.6, 0.8, 0.9};
  for (int i = 0; i < 3; ++i) {
    const std::string dir = absl::StrCat(out, "/cells/", (*cells)[i].DirName());
    std::filesystem::create_directories(dir);
    FixtureEvalRow row;
    row.sr = srs[i];
    row.itr = 0.01 * (i + 1);
    WriteOrDie(dir + "/eval.json", FixtureEvalJson({row}));
    WriteOrDie(dir + "/cell.json", "{}");
  }
  const std::string unfinished = absl::StrCat(out, "/cells/", (*cells)[3].DirName());
  std::filesystem::create_directories(unfinished);
  WriteOrDie(unfinished + "/eval.json", FixtureEvalJson({FixtureEvalRow{20, 0.0}}));

  const auto md = WriteGridResults(out, params, *cells);
  ASSERT_TRUE(md.ok()) << md.status();
  EXPECT_NE(md->find("| 2 | 0.1 | 20 | 2/2 | 70.0 ± 14.1 |"), std::string::npos) << *md;
  EXPECT_NE(md->find("| 8 | 0.1 | 20 | 1/2 | 90.0 |"), std::string::npos) << *md;
  EXPECT_NE(md->find("3 of 4 cells finished"), std::string::npos);
  const std::string csv = crowdrl::testing::ReadFileOrDie(out + "/grid.csv");
  EXPECT_NE(csv.find("2,0.1,20,2,2,0.7,0.141421"), std::string::npos) << csv;
  const std::string cells_csv = crowdrl::testing::ReadFileOrDie(out + "/grid_cells.csv");
  EXPECT_EQ(std::count(cells_csv.begin(), cells_csv.end(), '\n'), 4);  // header + 3 cells
  for (const char* svg : {"/heatmap_sr.svg", "/heatmap_itr.svg"}) {
    EXPECT_EQ(crowdrl::testing::CheckXml(crowdrl::testing::ReadFileOrDie(out + svg)), "") << svg;
  }
  // SR means 70 and 90 %; ITR means 1.5 and 3.0 %.
  const std::string sr = crowdrl::testing::ReadFileOrDie(out + "/heatmap_sr.svg");
  EXPECT_NE(sr.find(">70.0<"), std::string::npos);
  EXPECT_NE(sr.find(">90.0<"), std::string::npos);
  const std::string itr = crowdrl::testing::ReadFileOrDie(out + "/heatmap_itr.svg");
  EXPECT_NE(itr.find(">1.5<"), std::string::npos);
  EXPECT_NE(itr.find(">3.0<"), std::string::npos);
}

TEST(GridResultsTest, NoFinishedCellsStillWritesTheTable) {
  const std::string out = crowdrl::testing::MakeTempDir("grid_results_empty");
  const std::vector<GridParam> params = {{"ppo.lr", {"1e-4", "3e-4"}}};
  const auto cells = ExpandGrid(params, 1, 0);
  ASSERT_TRUE(cells.ok());
  const auto md = WriteGridResults(out, params, *cells);
  ASSERT_TRUE(md.ok()) << md.status();
  EXPECT_NE(md->find("| 1e-4 | - | 0/1 | - |"), std::string::npos) << *md;
  EXPECT_NE(md->find("0 of 2 cells finished"), std::string::npos);
}

}  // namespace
}  // namespace crowdrl::experiments
