// Tests for env/rng.h: numpy-legacy MT19937 against numpy 1.24 reference draws.
#include "env/rng.h"

#include "gtest/gtest.h"
#include "tests/test_util.h"

namespace crowdrl::env {
namespace {

using ::crowdrl::testing::Field;

TEST(NumpyRandomTest, MatchesNumpyReferenceDraws) {
  const auto root = testing::ParseJsonOrDie(
      testing::ReadFileOrDie(testing::SharedTestdata("numpy_mt19937_vectors.json")));
  const auto& cases = Field(root, "cases").list_value().values();
  ASSERT_GE(cases.size(), 5);
  for (const auto& c : cases) {
    const uint32_t seed = static_cast<uint32_t>(Field(c, "seed").number_value());
    SCOPED_TRACE(seed);
    NumpyRandom rng(seed);
    for (const auto& v : Field(c, "random_x5").list_value().values()) {
      EXPECT_EQ(rng.Random(), v.number_value());
    }
    for (const auto& v : Field(c, "then_uniform_-6_6_x4").list_value().values()) {
      EXPECT_EQ(rng.Uniform(-6, 6), v.number_value());
    }
    const auto& attrs = Field(c, "then_uniform_0.5_1.5_then_0.3_0.5").list_value();
    EXPECT_EQ(rng.Uniform(0.5, 1.5), attrs.values(0).number_value());
    EXPECT_EQ(rng.Uniform(0.3, 0.5), attrs.values(1).number_value());
    for (const auto& v : Field(c, "then_randint_0_20_x5").list_value().values()) {
      EXPECT_EQ(rng.RandInt(0, 20), static_cast<int64_t>(v.number_value()));
    }
    // randint over a single value consumes no draw: the next random() is the
    // one numpy returned right after it.
    EXPECT_EQ(rng.RandInt(20, 21),
              static_cast<int64_t>(Field(c, "then_randint_20_21").number_value()));
    EXPECT_EQ(rng.Random(), Field(c, "then_random").number_value());
  }
}

TEST(NumpyRandomTest, SeedIsStdMt19937InitGenrand) {
  NumpyRandom rng(5489);
  std::mt19937 reference(5489);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(rng.NextUint32(), reference());
}

TEST(NumpyRandomTest, RandIntStaysInRangeAndReseedRepeats) {
  NumpyRandom a(42);
  for (int i = 0; i < 1000; ++i) {
    const int64_t v = a.RandInt(-3, 4);
    EXPECT_GE(v, -3);
    EXPECT_LT(v, 4);
  }
  NumpyRandom b(7), c(7);
  b.Random();
  b.Seed(7);
  EXPECT_EQ(b.Random(), c.Random());
  // Ranges wider than 32 bits take 64-bit draws.
  const int64_t big = a.RandInt(0, int64_t{1} << 40);
  EXPECT_GE(big, 0);
  EXPECT_LT(big, int64_t{1} << 40);
}

}  // namespace
}  // namespace crowdrl::env
