// Tests for common/csv.h: the strict numeric CSV reader.
#include "common/csv.h"

#include "gtest/gtest.h"

namespace crowdrl {
namespace {

TEST(CsvTest, ParsesHeaderAndRows) {
  const auto t = ParseNumericCsv("a,b\n1,2.5\n\n-3,4e-1\n", "x.csv", {"a", "b"});
  ASSERT_TRUE(t.ok()) << t.status();
  ASSERT_EQ(t->rows.size(), 2u);
  EXPECT_DOUBLE_EQ(t->rows[1][0], -3.0);
  EXPECT_DOUBLE_EQ(t->rows[1][1], 0.4);
  EXPECT_EQ(t->line_numbers[1], 4);
}

TEST(CsvTest, RejectsBadInputWithLineNumbers) {
  EXPECT_EQ(ParseNumericCsv("a,c\n1,2\n", "x.csv", {"a", "b"}).status().code(),
            absl::StatusCode::kInvalidArgument);
  const auto short_row = ParseNumericCsv("a,b\n1\n", "x.csv", {"a", "b"});
  EXPECT_EQ(short_row.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(short_row.status().message().find("x.csv:2"), std::string::npos);
  EXPECT_EQ(ParseNumericCsv("a,b\n1,zz\n", "x.csv", {"a", "b"}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseNumericCsv("a,b\n1,inf\n", "x.csv", {"a", "b"}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseNumericCsv("", "x.csv", {"a", "b"}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace crowdrl
