// The result files' JSON through their schema (common/proto_json.h,
// proto/crowdrl/v1/results.proto).
#include "common/proto_json.h"

#include <cmath>
#include <filesystem>

#include "crowdrl/v1/results.pb.h"
#include "gtest/gtest.h"
#include "tests/test_util.h"

namespace crowdrl {
namespace {

TEST(ProtoJsonTest, RoundTripsAnEvalFileKeepingZerosAndAbsentValues) {
  v1::EvalResult file;
  file.set_robot_policy("orca");
  file.set_cases(3);
  file.set_first_seed(1425);
  v1::EvalRow& row = *file.add_results();
  row.set_humans(20);
  row.set_success_rate(0.0);  // a zero that must be written
  row.set_collision_rate(1.0);
  // navigation_time_s undefined (no success): absent.
  const std::string json = ProtoToJson(file);
  EXPECT_NE(json.find("\"success_rate\":0"), std::string::npos) << json;
  EXPECT_NE(json.find("\"first_seed\":1425"), std::string::npos) << json;
  EXPECT_NE(json.find("\"threads\":0"), std::string::npos) << json;
  EXPECT_EQ(json.find("navigation_time_s"), std::string::npos) << json;
  EXPECT_EQ(json.back(), '\n');

  const std::string dir = testing::MakeTempDir("proto_json");
  ASSERT_TRUE(WriteProtoJson(dir + "/eval.json", file).ok());
  v1::EvalResult back;
  ASSERT_TRUE(ReadProtoJson(dir + "/eval.json", &back).ok());
  EXPECT_EQ(back.SerializeAsString(), file.SerializeAsString());
  EXPECT_TRUE(back.results(0).has_success_rate());
  EXPECT_FALSE(back.results(0).has_navigation_time_s());
}

TEST(ProtoJsonTest, ReadsOlderAndNewerFiles) {
  // Older files wrote undefined values as null; a newer one may carry fields
  // this build does not know.
  v1::EvalResult file;
  ASSERT_TRUE(ProtoFromJson(R"({"cases": 5, "future_field": [1, 2],
                               "results": [{"humans": 10, "success_rate": 0.5,
                                            "navigation_time_s": null}]})",
                            "x.json", &file)
                  .ok());
  EXPECT_EQ(file.cases(), 5);
  ASSERT_EQ(file.results_size(), 1);
  EXPECT_DOUBLE_EQ(file.results(0).success_rate(), 0.5);
  EXPECT_FALSE(file.results(0).has_navigation_time_s());
}

TEST(ProtoJsonTest, ErrorsNameTheFileAndTheMessage) {
  v1::EvalResult file;
  const absl::Status bad = ProtoFromJson(R"({"cases": "many"})", "runs/a/eval.json", &file);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.message().find("runs/a/eval.json"), absl::string_view::npos) << bad;
  EXPECT_NE(bad.message().find("crowdrl.v1.EvalResult"), absl::string_view::npos) << bad;
  EXPECT_FALSE(ProtoFromJson("{\"results\": [", "broken.json", &file).ok());
  const absl::Status missing = ReadProtoJson("/nonexistent/eval.json", &file);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("/nonexistent/eval.json"), absl::string_view::npos);
}

}  // namespace
}  // namespace crowdrl
