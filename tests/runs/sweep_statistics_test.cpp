#include "runs/sweep_statistics.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace mrnav::runs {
namespace {

// By hand: 1, 2, 4, 7 (and a NaN, not counted): mean 14/4 = 3.5; squares of the deviations
// 6.25 + 2.25 + 0.25 + 12.25 = 21, sd sqrt(21/3) = sqrt(7); ranks (n-1)q = 0.15, 1.5, 2.85:
// p5 = 1 + 0.15 (2 - 1) = 1.15, p50 = 2 + 0.5 (4 - 2) = 3, p95 = 4 + 0.85 (7 - 4) = 6.55.
TEST(Summarize, MatchesTheHandComputedValues) {
  const Summary s = summarize({7.0, 1.0, std::nan(""), 4.0, 2.0});
  EXPECT_EQ(s.n, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 3.5);
  EXPECT_DOUBLE_EQ(s.sd, std::sqrt(7.0));
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 7.0);
  EXPECT_DOUBLE_EQ(s.p5, 1.15);
  EXPECT_DOUBLE_EQ(s.p50, 3.0);
  EXPECT_DOUBLE_EQ(s.p95, 6.55);
}

TEST(Summarize, OneValueHasNoSpreadAndNoneHasNothing) {
  const Summary one = summarize({2.5});
  EXPECT_EQ(one.n, 1u);
  EXPECT_DOUBLE_EQ(one.p95, 2.5);
  EXPECT_TRUE(std::isnan(one.sd));
  EXPECT_TRUE(summary_json(one).at("sd").is_null());
  const Summary none = summarize({std::nan("")});
  EXPECT_EQ(none.n, 0u);
  EXPECT_TRUE(summary_json(none).at("mean").is_null());
}

}  // namespace
}  // namespace mrnav::runs
