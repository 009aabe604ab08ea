// SVG pictures and the PNG encoder: well-formed output, the right content,
// risk values against hand-computed ones.
#include "experiments/render.h"

#include <cmath>
#include <regex>

#include "absl/strings/escaping.h"
#include "config/config.h"
#include "config/env_params.h"
#include "env/robot_policy.h"
#include "experiments/results.h"
#include "experiments/svg.h"
#include "gtest/gtest.h"
#include "tests/experiments/fixtures.h"
#include "tests/experiments/xml_check.h"
#include "tests/test_util.h"

namespace crowdrl::experiments {
namespace {

using ::crowdrl::testing::CheckXml;

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

uint32_t BigEndian(const std::string& s, size_t at) {
  return (static_cast<uint32_t>(static_cast<uint8_t>(s[at])) << 24) |
         (static_cast<uint32_t>(static_cast<uint8_t>(s[at + 1])) << 16) |
         (static_cast<uint32_t>(static_cast<uint8_t>(s[at + 2])) << 8) |
         static_cast<uint32_t>(static_cast<uint8_t>(s[at + 3]));
}

TEST(XmlCheckTest, CatchesMalformedDocuments) {
  EXPECT_EQ(CheckXml("<svg a=\"1\"><g/></svg>"), "");
  EXPECT_NE(CheckXml("<svg><g></svg>"), "");
  EXPECT_NE(CheckXml("<svg a=1></svg>"), "");
  EXPECT_NE(CheckXml("<svg>a & b</svg>"), "");
  EXPECT_NE(CheckXml("<svg></svg><svg></svg>"), "");
  EXPECT_NE(CheckXml("<svg>"), "");
}

TEST(SvgTest, EscapesTextAndDrawsPlotsAndHeatmaps) {
  Series s{"a <b> & \"c\"", {0, 1, 2, 3}, {1, std::nan(""), 3, 4}, ""};
  const std::string plot = LinePlot({s}, PlotOptions{"title & more", "x", "y"});
  EXPECT_EQ(CheckXml(plot), "");
  EXPECT_NE(plot.find("a &lt;b&gt; &amp; &quot;c&quot;"), std::string::npos);
  // The NaN breaks the line: a dot for (0, 1) and a polyline for 2..3.
  EXPECT_EQ(Count(plot, "<polyline"), 1);
  const std::string grid = PlotGrid({{{s}, PlotOptions{}}, {{s}, PlotOptions{}}}, 2);
  EXPECT_EQ(CheckXml(grid), "");
  const std::string heat =
      Heatmap({{1.0, std::nan("")}, {3.0, 4.0}}, {"r1", "r2"}, {"c1", "c2"}, HeatmapOptions{});
  EXPECT_EQ(CheckXml(heat), "");
  EXPECT_EQ(Count(heat, "<rect"), 4);
  EXPECT_NE(heat.find(">4.0<"), std::string::npos);
  EXPECT_NE(heat.find(">-<"), std::string::npos);
  EXPECT_EQ(ColorMap(0.0), "#440154");
  EXPECT_EQ(ColorMap(1.0), "#fde725");
}

TEST(PngTest, ValidSignatureChunksAndPixels) {
  // 2 x 2: red, green / blue, white.
  const std::vector<uint8_t> rgb = {255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255};
  const std::string png = EncodePng(2, 2, rgb);
  ASSERT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(BigEndian(png, 8), 13u);
  EXPECT_EQ(png.substr(12, 4), "IHDR");
  EXPECT_EQ(BigEndian(png, 16), 2u);
  EXPECT_EQ(BigEndian(png, 20), 2u);
  // IHDR's CRC for 2x2 8-bit RGB, from the PNG specification's algorithm.
  EXPECT_EQ(BigEndian(png, 29), 0xfdd49a73u);
  // The end chunk has the fixed CRC AE 42 60 82.
  EXPECT_EQ(png.substr(png.size() - 12), std::string("\0\0\0\0IEND\xae\x42\x60\x82", 12));
  // The stored deflate block holds the scanlines verbatim (filter byte 0).
  const size_t idat = png.find("IDAT");
  ASSERT_NE(idat, std::string::npos);
  const std::string z = png.substr(idat + 4, BigEndian(png, idat - 4));
  EXPECT_EQ(z.substr(0, 2), "\x78\x01");
  EXPECT_EQ(static_cast<uint8_t>(z[2]), 1);  // final stored block
  const std::string raw = z.substr(7, 14);
  EXPECT_EQ(raw, std::string("\0\xff\0\0\0\xff\0\0\0\0\xff\xff\xff\xff", 14));
}

TEST(RiskTest, MatchesHandComputedValuesAndSensorRange) {
  RiskScene scene;
  // Human 1 at 3 m moving at 1 m/s; human 2 at 1 m moving at 0.5 m/s; human
  // 3 at 10 m (surface 9.4 m): outside the 5 m sensor range.
  scene.positions = {{3, 0}, {0, 1}, {10, 0}};
  scene.velocities = {{1, 0}, {0, 0.5}, {1, 0}};
  scene.radii = {0.3, 0.3, 0.3};
  const double sigma = 2.0;
  const double expected = 1.0 * std::exp(-9.0 / 8.0) + 0.5 * std::exp(-1.0 / 8.0);
  EXPECT_NEAR(RiskAt(scene, {0, 0}, sigma), expected, 1e-12);
  const std::string svg = RenderRiskFieldSvg(scene, {2, 8}, 16);
  EXPECT_EQ(CheckXml(svg), "");
  EXPECT_EQ(Count(svg, "<image"), 2);
  EXPECT_NE(svg.find("sigma = 8"), std::string::npos);
  // The panels are valid PNGs of the requested size.
  const std::regex data("base64,([A-Za-z0-9+/=]+)\"");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(svg, m, data));
  std::string png;
  ASSERT_TRUE(absl::Base64Unescape(m[1].str(), &png));
  EXPECT_EQ(png.substr(1, 3), "PNG");
  EXPECT_EQ(BigEndian(png, 16), 16u);
}

TEST(EpisodeRenderTest, AnimatedAndStaticSvgOfARealEpisode) {
  auto config = LoadRunConfig("", {"env.human_num=5"});
  ASSERT_TRUE(config.ok());
  env::CrowdEnv env(ToEnvParams(config->env()), ToRewardParams(config->reward()));
  env::GoalPolicy goal;
  const EpisodeTrace trace = RecordEpisode(env, goal, 1425);
  ASSERT_GE(trace.frames.size(), 2u);
  EXPECT_EQ(static_cast<int>(trace.frames.size()) - 1, env.episode().steps);
  EXPECT_EQ(trace.frames.front().humans.size(), 5u);
  EXPECT_EQ(trace.predict_steps, 5);
  EXPECT_EQ(trace.frames.front().predictions.size(), 25u);
  EXPECT_NE(trace.outcome, env::Outcome::kNothing);

  EpisodeSvgOptions animated;
  const std::string a = RenderEpisodeSvg(trace, animated);
  EXPECT_EQ(CheckXml(a), "");
  // Robot, sensor ring and time bar are animated, plus each human (x, y,
  // colour) and its 5 predictions (x, y, opacity).
  EXPECT_EQ(Count(a, "<animate "), 2 + 2 + 1 + 5 * 3 + 5 * 5 * 3);
  EXPECT_NE(a.find(env::OutcomeName(trace.outcome)), std::string::npos);
  EpisodeSvgOptions still;
  still.animate = false;
  const std::string s = RenderEpisodeSvg(trace, still);
  EXPECT_EQ(CheckXml(s), "");
  EXPECT_EQ(Count(s, "<animate"), 0);
  // 5 humans + the robot (a respawned human's path has a break).
  EXPECT_GE(Count(s, "<polyline"), 6);
}

TEST(ResultsTest, EveryMetricIsAnOptionalDoubleOfEvalRow) {
  // eval.json's reader and writer find each metric's field by its JSON key.
  for (int k = 0; k < kNumMetrics; ++k) {
    const char* key = MetricJsonKey(static_cast<Metric>(k));
    const google::protobuf::FieldDescriptor* field =
        crowdrl::v1::EvalRow::descriptor()->FindFieldByName(key);
    ASSERT_NE(field, nullptr) << key;
    EXPECT_EQ(field->type(), google::protobuf::FieldDescriptor::TYPE_DOUBLE) << key;
    EXPECT_TRUE(field->has_presence()) << key;
  }
}

TEST(ResultsTest, WritesEvalRowsLeavingUndefinedMetricsAbsent) {
  env::EvalMetrics m;
  m.episodes = 4;
  m.success_rate = 0.0;
  m.collision_rate = 0.75;
  m.timeout_rate = 0.25;
  m.nav_time = std::nan("");
  m.path_length = std::nan("");
  m.intrusion_ratio = 0.5;
  m.social_distance = 0.3;
  m.mean_return = -12.5;
  crowdrl::v1::EvalRow row;
  SetEvalMetrics(m, &row);
  EXPECT_TRUE(row.has_success_rate());
  EXPECT_EQ(row.success_rate(), 0.0);
  EXPECT_EQ(row.collision_rate(), 0.75);
  EXPECT_EQ(row.timeout_rate(), 0.25);
  EXPECT_FALSE(row.has_navigation_time_s());
  EXPECT_FALSE(row.has_path_length_m());
  EXPECT_EQ(row.intrusion_time_ratio(), 0.5);
  EXPECT_EQ(row.social_distance_m(), 0.3);
  EXPECT_EQ(row.mean_return(), -12.5);
}

TEST(ResultsTest, ReadsEvalFilesCurvesAndSpreads) {
  const std::string dir = crowdrl::testing::MakeTempDir("results");
  crowdrl::testing::WriteOrDie(
      dir + "/eval.json",
      crowdrl::testing::FixtureEvalJson({{10, 0.9, 15, 20, 0.02, 0.45}, {30, 0.5, 25, 24, 0.1, 0.4}}));
  const auto eval = ReadEvalFile(dir + "/eval.json");
  ASSERT_TRUE(eval.ok()) << eval.status();
  ASSERT_EQ(eval->rows.size(), 2u);
  EXPECT_EQ(eval->rows[1].humans, 30);
  EXPECT_DOUBLE_EQ(eval->rows[1].m[kSr], 0.5);
  EXPECT_DOUBLE_EQ(eval->rows[0].m[kCollision], 0.1);
  EXPECT_DOUBLE_EQ(MetricDisplay(kItr, eval->rows[1].m[kItr]), 10.0);
  crowdrl::testing::WriteOrDie(dir + "/bad.json", "{\"results\": [{\"humans\": 3}]}");
  EXPECT_FALSE(ReadEvalFile(dir + "/bad.json").ok());
  // The robot alone (--humans=0) is a valid evaluation.
  crowdrl::testing::WriteOrDie(dir + "/alone.json",
                               "{\"results\": [{\"humans\": 0, \"success_rate\": 1}]}");
  EXPECT_TRUE(ReadEvalFile(dir + "/alone.json").ok());
  crowdrl::testing::WriteOrDie(dir + "/broken.json", "{\"results\": [");
  const auto broken = ReadEvalFile(dir + "/broken.json");
  ASSERT_FALSE(broken.ok());
  EXPECT_NE(broken.status().message().find("broken.json"), std::string::npos);

  crowdrl::testing::WriteOrDie(dir + "/curves.csv", crowdrl::testing::FixtureCurves(3));
  const auto curves = ReadCurves(dir + "/curves.csv");
  ASSERT_TRUE(curves.ok()) << curves.status();
  EXPECT_EQ(curves->rows, 3u);
  EXPECT_TRUE(std::isnan(curves->columns.at("success_rate")[0]));
  EXPECT_DOUBLE_EQ(curves->columns.at("success_rate")[1], 0.25);
  EXPECT_DOUBLE_EQ(curves->columns.at("env_steps")[2], 1440);
  crowdrl::testing::WriteOrDie(dir + "/short.csv", "a,b\n1\n");
  EXPECT_FALSE(ReadCurves(dir + "/short.csv").ok());

  const Spread s = SpreadOf({1.0, 2.0, std::nan(""), 3.0});
  EXPECT_EQ(s.n, 3);
  EXPECT_DOUBLE_EQ(s.mean, 2.0);
  EXPECT_DOUBLE_EQ(s.stddev, 1.0);
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_EQ(FormatSpread(kSr, SpreadOf({0.5, 0.7})), "60.0 ± 14.1");
  EXPECT_EQ(FormatSpread(kNt, SpreadOf({12.0})), "12.00");
  EXPECT_EQ(FormatSpread(kNt, SpreadOf({})), "-");
}

}  // namespace
}  // namespace crowdrl::experiments
