#include "common/sim/metrics.h"

#include <cmath>

#include <gtest/gtest.h>

namespace skysep::sim {
namespace {

TEST(MetricsTest, RollingMeanIsNumpysValidConvolution) {
  const std::vector<double> s = {1, 2, 3, 4, 5};
  const auto m = RollingMean(s, 3);
  ASSERT_EQ(m.size(), 3u);
  EXPECT_DOUBLE_EQ(m[0], 2.0);
  EXPECT_DOUBLE_EQ(m[2], 4.0);
  EXPECT_TRUE(RollingMean(s, 6).empty());
}

TEST(MetricsTest, BestEpisodeIsTheZeroBasedWindowStart) {
  // Window 2: means 5, 2, 3, 8 -> min 2 at window 1, max 8 at window 3.
  const std::vector<double> s = {6, 4, 0, 6, 10};
  const RollingBest lo = BestRollingMean(s, 2, /*maximize=*/false);
  ASSERT_TRUE(lo.valid);
  EXPECT_DOUBLE_EQ(lo.value, 2.0);
  EXPECT_EQ(lo.episode, 1);
  const RollingBest hi = BestRollingMean(s, 2, true);
  EXPECT_DOUBLE_EQ(hi.value, 8.0);
  EXPECT_EQ(hi.episode, 3);
  EXPECT_FALSE(BestRollingMean(s, 10, true).valid);
}

TEST(MetricsTest, TiesKeepTheFirstWindow) {
  const std::vector<double> s = {1, 1, 1, 1};
  EXPECT_EQ(BestRollingMean(s, 2, true).episode, 0);
}

TEST(MetricsTest, Window100OverAStepSeries) {
  std::vector<double> s(300, -10.0);
  for (int i = 150; i < 250; ++i) s[i] = -2.0;
  const RollingBest b = BestRollingMean(s, 100, true);
  EXPECT_DOUBLE_EQ(b.value, -2.0);
  EXPECT_EQ(b.episode, 150);
}

TEST(MetricsTest, EpisodeAccumulatorFollowsTheSpecsDefinitions) {
  EpisodeAccumulator acc;
  // Two steps, 4 aircraft: 2 then 1 aircraft in conflict; drift 0.1 then 0.3 rad.
  acc.Add({-1.0, 2, 0.1}, 4);
  acc.Add({-0.5, 1, 0.3}, 4);
  const EpisodeMetrics m = acc.Result();
  EXPECT_DOUBLE_EQ(m.reward, -1.5);
  EXPECT_DOUBLE_EQ(m.intrusions, 0.75);  // 2/4 + 1/4 intrusion steps per aircraft
  EXPECT_NEAR(m.drift_deg, 0.2 * 180 / M_PI, 1e-12);
  EXPECT_EQ(m.steps, 2);
}

TEST(MetricsTest, SummaryHasMeanAndStandardError) {
  const std::vector<double> s = {1, 2, 3, 4};
  const SeriesSummary sum = Summarize(s, 2, true);
  EXPECT_DOUBLE_EQ(sum.mean, 2.5);
  EXPECT_NEAR(sum.sem, std::sqrt(1.6666666666666667 / 4), 1e-12);
  EXPECT_DOUBLE_EQ(sum.best.value, 3.5);
}

}  // namespace
}  // namespace skysep::sim
