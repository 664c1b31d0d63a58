#include "common/stats.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace skysep {
namespace {

TEST(StatsTest, TQuantilesMatchTheTables) {
  // Two-sided 95 % critical values (any statistics table).
  EXPECT_NEAR(StudentTQuantile(0.975, 1), 12.7062, 1e-4);
  EXPECT_NEAR(StudentTQuantile(0.975, 2), 4.3027, 1e-4);
  EXPECT_NEAR(StudentTQuantile(0.975, 4), 2.7764, 1e-4);
  EXPECT_NEAR(StudentTQuantile(0.975, 10), 2.2281, 1e-4);
  EXPECT_NEAR(StudentTQuantile(0.975, 499), 1.9647, 1e-4);
  EXPECT_NEAR(StudentTQuantile(0.995, 30), 2.7500, 1e-4);
  EXPECT_NEAR(StudentTQuantile(0.025, 10), -2.2281, 1e-4);
  EXPECT_DOUBLE_EQ(StudentTQuantile(0.5, 3), 0.0);
}

TEST(StatsTest, PairedIntervalOfAHandComputedExample) {
  // Differences a - b = 1, 2, 3, 4, 5: mean 3, sd sqrt(2.5), half width
  // t_{0.975, 4} sd / sqrt(5) = 2.776445 x 1.581139 / 2.236068 = 1.963243.
  const std::vector<double> a = {11, 12, 13, 14, 15};
  const std::vector<double> b = {10, 10, 10, 10, 10};
  const MeanInterval d = PairedTInterval(a, b);
  ASSERT_TRUE(d.valid);
  EXPECT_EQ(d.n, 5);
  EXPECT_DOUBLE_EQ(d.mean, 3.0);
  EXPECT_NEAR(d.sd, std::sqrt(2.5), 1e-12);
  EXPECT_NEAR(d.low, 3.0 - 1.963243, 1e-5);
  EXPECT_NEAR(d.high, 3.0 + 1.963243, 1e-5);
}

TEST(StatsTest, APolicyAgainstItselfDiffersByZero) {
  const std::vector<double> a = {-3.5, 1.25, 8, 0, 2};
  const MeanInterval d = PairedTInterval(a, a);
  EXPECT_DOUBLE_EQ(d.mean, 0.0);
  EXPECT_LE(d.low, 0.0);
  EXPECT_GE(d.high, 0.0);
}

TEST(StatsTest, OneValueHasNoSpread) {
  const std::vector<double> a = {4};
  const MeanInterval m = TInterval(a);
  EXPECT_FALSE(m.valid);
  EXPECT_DOUBLE_EQ(m.low, 4.0);
  EXPECT_DOUBLE_EQ(m.high, 4.0);
  EXPECT_EQ(TInterval(std::vector<double>{}).n, 0);
}

TEST(StatsTest, QuantilesInterpolateLikeNumpy) {
  const std::vector<double> v = {4, 1, 3, 2, 5};  // sorted 1..5
  EXPECT_DOUBLE_EQ(Quantile(v, 0.5), 3.0);
  EXPECT_DOUBLE_EQ(Quantile(v, 0.05), 1.2);  // position 0.2 between 1 and 2
  EXPECT_DOUBLE_EQ(Quantile(v, 1.0), 5.0);
  EXPECT_TRUE(std::isnan(Quantile(std::vector<double>{}, 0.5)));
}

}  // namespace
}  // namespace skysep
