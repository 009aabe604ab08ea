// Reports from small fixture runs: Table 1/2/3-shaped tables with the
// paper's numbers, curves and episodes as SVG, Markdown and HTML.
#include "experiments/report.h"

#include <cmath>
#include <filesystem>

#include "absl/strings/str_cat.h"
#include "config/config.h"
#include "experiments/grid.h"
#include "experiments/results.h"
#include "gtest/gtest.h"
#include "tests/experiments/fixtures.h"
#include "tests/experiments/xml_check.h"
#include "tests/test_util.h"

namespace crowdrl::experiments {
namespace {

using ::crowdrl::testing::FixtureEvalJson;
using ::crowdrl::testing::FixtureEvalRow;
using ::crowdrl::testing::ReadFileOrDie;
using ::crowdrl::testing::WriteOrDie;

constexpr char kBegin[] = "<!-- crowdrl report: begin -->";
constexpr char kEnd[] = "<!-- crowdrl report: end -->";

// A finished `crowdrl train` run directory.
std::string FixtureRun(const std::string& root, const std::string& name,
                       const std::vector<std::string>& sets, double sr, bool density) {
  const std::string dir = root + "/" + name;
  std::filesystem::create_directories(dir + "/checkpoints");
  // The paper's crowd (the embedded default is the 5-human quick start).
  std::vector<std::string> paper = {"env.human_num=20"};
  paper.insert(paper.end(), sets.begin(), sets.end());
  auto config = LoadRunConfig("", paper);
  EXPECT_TRUE(config.ok()) << config.status();
  WriteOrDie(dir + "/config.textproto", ConfigToText(*config));
  WriteOrDie(dir + "/curves.csv", crowdrl::testing::FixtureCurves(30));
  WriteOrDie(dir + "/checkpoints/ckpt-000000030.pt", "not read by the report itself");
  FixtureEvalRow row;
  row.sr = sr;
  WriteOrDie(dir + "/eval.json", FixtureEvalJson({row}, 500));
  if (density) {
    std::vector<FixtureEvalRow> rows;
    for (int h : {10, 15, 20, 25, 30}) rows.push_back({h, sr - 0.01 * (h - 20), 18, 23, 0.03, 0.4});
    WriteOrDie(dir + "/density.json", FixtureEvalJson(rows, 500));
  }
  return dir;
}

TEST(MethodNameTest, PaperVocabulary) {
  auto name = [](const std::vector<std::string>& sets) {
    return MethodName(*LoadRunConfig("", sets));
  };
  EXPECT_EQ(name({"env.predictor=const_vel", "reward.kind=crowdnav"}), "Const vel + HH Attn");
  EXPECT_EQ(name({"env.predictor=truth", "reward.kind=adaptive"}), "Truth + HH Attn With Ours");
  EXPECT_EQ(name({"policy.kind=dsrnn", "env.predictor=none", "reward.kind=crowdnav"}), "DS-RNN");
  EXPECT_EQ(name({"env.predictor=const_vel", "reward.kind=tgrf"}), "TGRF");
  EXPECT_EQ(name({"env.predictor=truth", "reward.kind=tgrf"}), "TGRF (Truth + HH Attn)");
}

class ReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = crowdrl::testing::MakeTempDir("report");
    base_ = FixtureRun(root_, "base_s1", {"reward.kind=crowdnav", "seed=1"}, 0.40, true);
    base2_ = FixtureRun(root_, "base_s2", {"reward.kind=crowdnav", "seed=2"}, 0.60, false);
    ours_ = FixtureRun(root_, "ours_s1", {"reward.kind=adaptive", "seed=1"}, 0.70, true);
    // A 2 x 1 sigma x lambda grid with one finished cell.
    grid_ = root_ + "/grid";
    const std::vector<GridParam> params = {{"reward.adaptive.sigma", {"6", "8"}},
                                           {"reward.adaptive.decay_rate", {"0.1"}}};
    const auto cells = ExpandGrid(params, 1, 0);
    ASSERT_TRUE(cells.ok());
    std::filesystem::create_directories(grid_ + "/cells/" + (*cells)[1].DirName());
    WriteOrDie(grid_ + "/grid.txt", GridDescription(params, 1, 0, "seed: 0\n"));
    WriteOrDie(grid_ + "/base_config.textproto",
               "env { human_num: 20 }\nreward { kind: \"adaptive\" }\n");
    const std::string cell = grid_ + "/cells/" + (*cells)[1].DirName();
    WriteOrDie(cell + "/eval.json", FixtureEvalJson({FixtureEvalRow{20, 0.85}}));
    WriteOrDie(cell + "/cell.json", "{}");
    WriteOrDie(cell + "/curves.csv", crowdrl::testing::FixtureCurves(5));
    ASSERT_TRUE(WriteGridResults(grid_, params, *cells).ok());
  }
  ReportOptions Options(const std::string& out) {
    ReportOptions o;
    o.dirs = {base_, base2_, ours_, grid_};
    o.out_path = out;
    o.render_episode = [this](const RunInfo& run, int index) -> absl::StatusOr<std::string> {
      rendered_.push_back(absl::StrCat(run.method, "#", index));
      return std::string("<?xml version=\"1.0\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\"/>\n");
    };
    return o;
  }
  std::string root_, base_, base2_, ours_, grid_;
  std::vector<std::string> rendered_;
};

TEST_F(ReportTest, MarkdownTablesBesideThePaperAndFigureFiles) {
  const auto written = WriteReport(Options(root_ + "/out/report.md"));
  ASSERT_TRUE(written.ok()) << written.status();
  const std::string md = ReadFileOrDie(root_ + "/out/report.md");
  // Table 1: two seeds of the baseline (SR 40 %, 60 %; the fixture's other
  // episodes all collide), one of ours; the paper's Const vel + HH Attn (79.0)
  // and With Ours (92.0) rows beside.
  EXPECT_NE(md.find("| Const vel + HH Attn | 20 | 2 | 50.0 ± 14.1 | 20.00 ± 0.00 | 22.00 ± 0.00 | "
                    "5.0 ± 0.0 | 0.40 ± 0.00 | 50.0 ± 14.1 | 0.0 ± 0.0 | "
                    "79.0 | 23.48 | 28.70 | 3.74 | 0.43 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| Const vel + HH Attn With Ours | 20 | 1 | 70.0 |"), std::string::npos);
  EXPECT_NE(md.find("| 0.40 | 30.0 | 0.0 | 92.0 | 16.98 | 22.66 | 5.82 | 0.41 |"),
            std::string::npos);
  // Table 2: density rows, ours beside the paper's "Ours" (30 humans: 82.0).
  EXPECT_NE(md.find("| 30 | 0.208 | Const vel + HH Attn With Ours | 1 | 60.0 | 18.00 | 23.00 | 3.0 | Ours |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| Ours | 82.0 | 20.83 | 25.48 | 6.74 |"), std::string::npos);
  EXPECT_NE(md.find("| 30 | 0.208 | Const vel + HH Attn | 1 | 30.0 | 18.00 | 23.00 | 3.0 | "
                    "GST + HH Attn | 75.0 |"),
            std::string::npos);
  // Table 3: the finished cell and the paper's sigma 8, lambda 0.1 (93.0);
  // the unfinished one as "-".
  EXPECT_NE(md.find("| 8 | 0.1 | 20 | 1/1 | 85.0 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 93.0 | 18.58 | 24.83 | 3.74 | 0.44 |"), std::string::npos);
  EXPECT_NE(md.find("| 6 | 0.1 | 20 | 0/1 | - |"), std::string::npos);
  // Figures: curves, heatmaps and one episode per method.
  EXPECT_EQ(rendered_, (std::vector<std::string>{"Const vel + HH Attn#0",
                                                 "Const vel + HH Attn With Ours#0"}));
  for (const std::string& f : *written) {
    if (f.size() > 4 && f.substr(f.size() - 4) == ".svg") {
      EXPECT_EQ(crowdrl::testing::CheckXml(ReadFileOrDie(f)), "") << f;
      const std::string name = std::filesystem::path(f).filename().string();
      EXPECT_NE(md.find("(report_files/" + name + ")"), std::string::npos) << name;
    }
  }
  EXPECT_TRUE(std::filesystem::exists(root_ + "/out/report_files/curves.svg"));
  EXPECT_TRUE(std::filesystem::exists(root_ + "/out/report_files/grid_heatmap_sr.svg"));
  // The grid's curves: one panel per sigma with a curve (only sigma 8 has one).
  const std::string curves = ReadFileOrDie(root_ + "/out/report_files/grid_curves.svg");
  EXPECT_NE(curves.find("sigma = 8"), std::string::npos);
  EXPECT_EQ(curves.find("sigma = 6"), std::string::npos);
  EXPECT_NE(curves.find("decay_rate=0.1"), std::string::npos);
}

TEST_F(ReportTest, HtmlIsOneFileWithInlineSvg) {
  ReportOptions o = Options(root_ + "/report.html");
  o.html = true;
  const auto written = WriteReport(o);
  ASSERT_TRUE(written.ok()) << written.status();
  EXPECT_EQ(written->size(), 1u);
  const std::string html = ReadFileOrDie(root_ + "/report.html");
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("<td>50.0 ± 14.1</td>"), std::string::npos);
  EXPECT_GE(static_cast<int>(std::count(html.begin(), html.end(), '\n')), 10);
  EXPECT_EQ(html.find("<?xml"), std::string::npos);  // prologs stripped when inlined
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(root_ + "/report_files"));
}

// The reference curve joins the return, entropy (doubled: per dimension in
// the file) and value-loss panels; a file without its columns is named.
TEST_F(ReportTest, ReferenceCurveIsDrawnBesideTheRuns) {
  ReportOptions o = Options(root_ + "/ref/report.md");
  o.reference_csv = root_ + "/reference.csv";
  WriteOrDie(o.reference_csv,
             "updates,env_steps,mean_return,entropy_per_dim,value_loss\n"
             "20,10080,-19.5,1.4194,23.7\n40,19680,-18.0,1.25,5.9\n");
  const auto written = WriteReport(o);
  ASSERT_TRUE(written.ok()) << written.status();
  const std::string curves = ReadFileOrDie(root_ + "/ref/report_files/curves.svg");
  EXPECT_EQ(crowdrl::testing::CheckXml(curves), "");
  size_t panels = 0;
  for (size_t at = curves.find("CrowdNav++ (reference)"); at != std::string::npos;
       at = curves.find("CrowdNav++ (reference)", at + 1)) {
    ++panels;
  }
  EXPECT_GE(panels, 3u);  // return, value loss, entropy (each legend names it)
  const std::string md = ReadFileOrDie(root_ + "/ref/report.md");
  EXPECT_NE(md.find("its entropy per dimension doubled"), std::string::npos);
  // The grid's curves show the reference over the cells' env steps only: the
  // finished cell's 5 updates (2,400 steps) end before its first point...
  const std::string grid_curves = root_ + "/ref/report_files/grid_curves.svg";
  EXPECT_EQ(ReadFileOrDie(grid_curves).find("CrowdNav++ (reference)"), std::string::npos);
  EXPECT_NE(ReadFileOrDie(grid_curves).find("training success rate, sigma = 8"), std::string::npos);
  // ...and 30 updates (14,400 steps) reach it.
  const auto cells = ExpandGrid(
      {{"reward.adaptive.sigma", {"6", "8"}}, {"reward.adaptive.decay_rate", {"0.1"}}}, 1, 0);
  ASSERT_TRUE(cells.ok());
  WriteOrDie(grid_ + "/cells/" + (*cells)[1].DirName() + "/curves.csv",
             crowdrl::testing::FixtureCurves(30));
  ASSERT_TRUE(WriteReport(o).ok());
  EXPECT_NE(ReadFileOrDie(grid_curves).find("CrowdNav++ (reference)"), std::string::npos);
  EXPECT_EQ(crowdrl::testing::CheckXml(ReadFileOrDie(grid_curves)), "");
  WriteOrDie(o.reference_csv, "updates,env_steps,mean_return\n20,10080,-19.5\n");
  const auto broken = WriteReport(o);
  ASSERT_FALSE(broken.ok());
  EXPECT_NE(broken.status().message().find("no column entropy_per_dim"), std::string::npos)
      << broken.status();
}

// A run's config.textproto is read as written, not revalidated: a GST run
// whose predictor file is not where the run found it is still reported.
TEST_F(ReportTest, RunWhosePredictorFileMovedIsStillReported) {
  const std::string gst = root_ + "/gst_s1";
  std::filesystem::rename(FixtureRun(root_, "gst_tmp", {"reward.kind=crowdnav"}, 0.5, false), gst);
  std::string config = ReadFileOrDie(gst + "/config.textproto");
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"predictor: \"const_vel\"", "predictor: \"gst\""},
           {"predictor_model: \"\"", "predictor_model: \"moved/gst.pt\""}}) {
    const size_t at = config.find(from);
    ASSERT_NE(at, std::string::npos) << from << " in " << config;
    config.replace(at, from.size(), to);
  }
  WriteOrDie(gst + "/config.textproto", config);
  ReportOptions o = Options(root_ + "/gst.md");
  o.dirs = {gst};
  const auto written = WriteReport(o);
  ASSERT_TRUE(written.ok()) << written.status();
  EXPECT_NE(ReadFileOrDie(root_ + "/gst.md").find("| GST + HH Attn | 20 | 1 | 50.0 |"),
            std::string::npos);
}

// The committed tables are a section of a hand-written page: the report
// replaces what stands between the markers, keeps the rest, and --check
// says whether the page is what the runs give, writing nothing.
TEST_F(ReportTest, SectionBetweenMarkersIsReplacedAndChecked) {
  const std::string page = root_ + "/results.md";
  WriteOrDie(page, absl::StrCat("# My results\n\nHand-written.\n\n", kBegin, "\nold\n", kEnd,
                                "\n\n## Notes\n\nKept.\n"));
  ReportOptions o = Options(page);
  o.dirs = {base_, base2_, ours_};
  o.check = true;
  const auto stale = WriteReport(o);
  ASSERT_FALSE(stale.ok());
  EXPECT_EQ(stale.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(stale.status().message().find(page), std::string::npos) << stale.status();
  EXPECT_NE(ReadFileOrDie(page).find("\nold\n"), std::string::npos);  // nothing written
  EXPECT_FALSE(std::filesystem::exists(root_ + "/results_files"));

  o.check = false;
  ASSERT_TRUE(WriteReport(o).ok());
  const std::string md = ReadFileOrDie(page);
  EXPECT_EQ(md.rfind("# My results\n\nHand-written.\n\n", 0), 0u) << md;
  EXPECT_NE(md.find("\n## Notes\n\nKept.\n"), std::string::npos) << md;
  EXPECT_EQ(md.find("\nold\n"), std::string::npos);
  EXPECT_EQ(md.find("# crowdrl report"), std::string::npos);  // no title inside a page
  EXPECT_NE(md.find("## Table 1: methods"), std::string::npos);
  // Run directories are linked relative to the page.
  EXPECT_NE(md.find("[" + base_ + "](base_s1)"), std::string::npos) << md;

  o.check = true;
  EXPECT_TRUE(WriteReport(o).ok());  // the same runs give the same bytes
  WriteOrDie(root_ + "/results_files/curves.svg", "<svg/>");
  const auto figure = WriteReport(o);
  ASSERT_FALSE(figure.ok());
  EXPECT_NE(figure.status().message().find("curves.svg"), std::string::npos) << figure.status();
}

// Adaptive minus fixed at 20 and 30 humans over seeds, with Welch's 95 %
// interval: SR 0.70 and 0.80 (adaptive) against 0.40 and 0.60 (fixed).
TEST_F(ReportTest, ClaimIsADifferenceOverSeedsWithAnInterval) {
  ReportOptions o = Options(root_ + "/claims.md");
  const std::string ours2 =
      FixtureRun(root_, "ours_s2", {"reward.kind=adaptive", "seed=2"}, 0.80, true);
  WriteOrDie(base2_ + "/density.json",
             FixtureEvalJson({FixtureEvalRow{20, 0.60}, FixtureEvalRow{30, 0.50}}, 500));
  o.dirs = {base_, base2_, ours_, ours2};
  ASSERT_TRUE(WriteReport(o).ok());
  const std::string md = ReadFileOrDie(root_ + "/claims.md");
  // Means 0.75 and 0.50; sd 0.0707 and 0.1414; se 0.1118; Welch df 1.47 -> 1;
  // t 12.706: 25 +- 142.1 pp.
  EXPECT_NE(md.find("| Const vel + HH Attn With Ours − Const vel + HH Attn | 20 | 2 vs 2 | "
                    "+25.0 [-117.1, +167.1] |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("not reproduced (the interval holds 0)"), std::string::npos);
  EXPECT_NE(md.find("| comparison | humans | seeds | ΔSR (pp) | Δcollision (pp) | ΔITR (pp) | "
                    "verdict | per seed: ΔSR (pp), paired bootstrap over cases |"),
            std::string::npos)
      << md;
  // At 30 humans: density.json's rows (0.70 - 0.10, 0.80 - 0.10 against 0.30, 0.50).
  EXPECT_NE(md.find("| Const vel + HH Attn With Ours − Const vel + HH Attn | 30 | 2 vs 2 | "
                    "+25.0 [-117.1, +167.1] | -25.0 "),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| not reproduced (the interval holds 0) | - |"), std::string::npos);
  // With episodes.csv for seed 1 of both (20 humans, 4 cases: the adaptive
  // run wins case 2 that the fixed one loses): +25 pp for that seed pair.
  const auto episodes = [](std::vector<bool> success) {
    std::vector<env::EpisodeSummary> e(success.size());
    for (size_t i = 0; i < e.size(); ++i) {
      e[i].seed = 1425 + static_cast<uint32_t>(i);
      e[i].steps = 10;
      e[i].outcome = success[i] ? env::Outcome::kReachGoal : env::Outcome::kCollision;
    }
    return absl::StrCat(kEpisodesCsvHeader, "\n", EpisodesCsvRows(20, e));
  };
  WriteOrDie(ours_ + "/episodes.csv", episodes({true, true, true, false}));
  WriteOrDie(base_ + "/episodes.csv", episodes({true, true, false, false}));
  ASSERT_TRUE(WriteReport(o).ok());
  const std::string paired = ReadFileOrDie(root_ + "/claims.md");
  EXPECT_NE(paired.find("| not reproduced (the interval holds 0) | s1: +25.0 [+0.0, +75.0] |"),
            std::string::npos)
      << paired;
  // One seed a side: a difference, no interval.
  o.dirs = {base_, ours_};
  ASSERT_TRUE(WriteReport(o).ok());
  const std::string one = ReadFileOrDie(root_ + "/claims.md");
  EXPECT_NE(one.find("| 20 | 1 vs 1 | +30.0 | "), std::string::npos) << one;
  EXPECT_NE(one.find("not settled: fewer than 2 seeds a side"), std::string::npos);
}

// Runs of one method with another network or budget are another row.
TEST_F(ReportTest, NetworkAndBudgetSeparateRows) {
  ReportOptions o = Options(root_ + "/rows.md");
  const std::string full = FixtureRun(
      root_, "full_s1", {"reward.kind=crowdnav", "policy.kind=crowdnav", "seed=1"}, 0.9, false);
  const std::string shorter = FixtureRun(
      root_, "short_s1", {"reward.kind=crowdnav", "ppo.total_env_steps=3000000"}, 0.2, false);
  o.dirs = {base_, base2_, full, shorter};
  ASSERT_TRUE(WriteReport(o).ok());
  const std::string md = ReadFileOrDie(root_ + "/rows.md");
  // Each name says what sets it apart from the method's other rows (the
  // embedded default's budget is 0.4 M steps).
  EXPECT_NE(md.find("| Const vel + HH Attn, lite network, 0.4 M steps | 20 | 2 | 50.0 ± 14.1 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| Const vel + HH Attn, crowdnav network, 0.4 M steps | 20 | 1 | 90.0 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| Const vel + HH Attn, lite network, 3 M steps | 20 | 1 | 20.0 |"),
            std::string::npos)
      << md;
  // The paper's row is the method's, whatever the network.
  EXPECT_NE(md.find("| 90.0 | 20.00 | 22.00 | 5.0 | 0.40 | 10.0 | 0.0 | 79.0 |"),
            std::string::npos);
}

TEST(WelchDifferenceTest, HandComputed) {
  // a: mean 2, var 1 (n 3); b: mean 1, var 0.125 (n 5); se^2 = 1/3 + 0.025 =
  // 0.358333; df = 0.358333^2 / ((1/3)^2 / 2 + 0.025^2 / 4) = 2.305 -> 2 (t 4.303).
  const Difference d = WelchDifference({1, 2, 3}, {0.5, 1, 1, 1, 1.5});
  EXPECT_EQ(d.n_a, 3);
  EXPECT_EQ(d.n_b, 5);
  EXPECT_DOUBLE_EQ(d.mean, 1.0);
  EXPECT_NEAR(d.hi - d.mean, 4.303 * std::sqrt(0.35833333333), 1e-9);
  EXPECT_NEAR(d.mean - d.lo, d.hi - d.mean, 1e-12);
  // NaN values are left out; one value a side has no interval.
  const Difference one = WelchDifference({0.9, std::nan("")}, {0.7});
  EXPECT_NEAR(one.mean, 0.2, 1e-12);
  EXPECT_TRUE(std::isnan(one.lo));
  EXPECT_TRUE(std::isnan(WelchDifference({}, {1.0}).mean));
  // Identical seeds: the interval is the point.
  const Difference same = WelchDifference({0.5, 0.5}, {0.25, 0.25});
  EXPECT_DOUBLE_EQ(same.lo, 0.25);
  EXPECT_DOUBLE_EQ(same.hi, 0.25);
}

// a succeeds where b fails on 10 of 100 cases and the reverse on none: the
// difference is 0.10; its bootstrap sd is sqrt(0.1 * 0.9 / 100) = 0.03, so
// the 95 % interval is about 0.10 +- 0.059, and the same inputs give the same
// interval.
TEST(PairedBootstrapTest, IntervalAroundThePairedDifference) {
  std::vector<double> a(100, 1.0), b(100, 1.0);
  for (int i = 0; i < 10; ++i) b[i * 7] = 0.0;
  const auto d = PairedBootstrap(a, b);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_DOUBLE_EQ(d->mean, 0.10);
  EXPECT_NEAR(d->lo, 0.10 - 1.96 * 0.03, 0.015);
  EXPECT_NEAR(d->hi, 0.10 + 1.96 * 0.03, 0.015);
  EXPECT_GE(d->lo, 0.0);
  const auto again = PairedBootstrap(a, b);
  EXPECT_EQ(again->lo, d->lo);
  EXPECT_EQ(again->hi, d->hi);
  // Identical policies: no difference on any resample.
  const auto same = PairedBootstrap(a, a);
  EXPECT_EQ(same->lo, 0.0);
  EXPECT_EQ(same->hi, 0.0);
  EXPECT_FALSE(PairedBootstrap(a, std::vector<double>(99, 1.0)).ok());
  EXPECT_FALSE(PairedBootstrap({}, {}).ok());
}

TEST(EpisodesCsvTest, RoundTripAndCaseOrder) {
  env::EpisodeSummary win, hit;
  win.seed = 1425;
  win.outcome = env::Outcome::kReachGoal;
  win.steps = 40;
  win.intrusion_steps = 4;
  hit.seed = 1426;
  hit.outcome = env::Outcome::kCollision;
  hit.steps = 10;
  const std::string dir = crowdrl::testing::MakeTempDir("episodes_csv");
  WriteOrDie(dir + "/episodes.csv", absl::StrCat(kEpisodesCsvHeader, "\n",
                                                 EpisodesCsvRows(20, {win, hit}),
                                                 EpisodesCsvRows(30, {hit})));
  const auto read = ReadEpisodesCsv(dir + "/episodes.csv");
  ASSERT_TRUE(read.ok()) << read.status();
  ASSERT_EQ(read->at(20).size(), 2u);
  EXPECT_TRUE(read->at(20)[0].success);
  EXPECT_DOUBLE_EQ(read->at(20)[0].itr, 0.1);
  EXPECT_EQ(read->at(20)[1].seed, 1426u);
  EXPECT_TRUE(read->at(20)[1].collision);
  EXPECT_EQ(read->at(30).size(), 1u);
  // A case missing from the sequence is an error naming the line.
  WriteOrDie(dir + "/gap.csv", absl::StrCat(kEpisodesCsvHeader, "\n", EpisodesCsvRows(20, {win}),
                                            "20,5,1430,1,0,0,40,10,10,0,1\n"));
  const auto gap = ReadEpisodesCsv(dir + "/gap.csv");
  ASSERT_FALSE(gap.ok());
  EXPECT_NE(gap.status().message().find("gap.csv:3"), std::string::npos) << gap.status();
}

TEST(WelchDifferenceTest, StudentQuantiles) {
  EXPECT_DOUBLE_EQ(StudentT975(1), 12.706);
  EXPECT_DOUBLE_EQ(StudentT975(30), 2.042);
  EXPECT_NEAR(StudentT975(48), 2.011, 0.002);  // tabulated 2.0106
  EXPECT_DOUBLE_EQ(StudentT975(5000), 1.960);
  EXPECT_TRUE(std::isnan(StudentT975(0)));
}

TEST_F(ReportTest, ErrorsNameTheDirectory) {
  ReportOptions o = Options(root_ + "/r.md");
  o.dirs = {root_ + "/nothing_here"};
  const auto missing = WriteReport(o);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("nothing_here"), std::string::npos);
  WriteOrDie(base_ + "/eval.json", "{ not json");
  o.dirs = {base_};
  const auto broken = WriteReport(o);
  ASSERT_FALSE(broken.ok());
  EXPECT_NE(broken.status().message().find("eval.json"), std::string::npos);
}

}  // namespace
}  // namespace crowdrl::experiments
