#include "common/sim/metrics.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/common/sim/sim_test_util.h"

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

namespace skysep::sim {
namespace {

// Flies `scene` for `steps` steps with `actions(t)` and returns the episode's safety measures.
template <typename ActionsAt>
SafetyMetrics Fly(const EnvParams& p, Scene scene, int steps, ActionsAt actions_at) {
  Kinematics k;
  ComputeKinematics(scene, &k);
  SafetyAccumulator acc;
  acc.Begin(p, scene, k);
  for (int t = 0; t < steps; ++t) {
    const std::vector<double> a = actions_at(t);
    StepDynamics(p, a, &scene, &k);
    acc.Add(scene, k);
  }
  return acc.Result();
}

TEST(SafetyMetricsTest, TwoAircraftCrossingAtAKnownMissDistance) {
  // A flies north from (0, -20 km), B east from (-20 km, 8 km), both at 200 m/s (1 km per 5 s
  // step). B - A = (s - 20 km, 28 km - s) after s km: closest at s = 24 km (step 24), where the
  // distance is 8 km / sqrt(2) = 5,657 m. Below S = 9,260 m while |s - 24 km| < 5,184 m: steps
  // 19..29, one entry, so one LoS event in 2 aircraft x 40 steps x 5 s = 1/9 aircraft-hour.
  const EnvParams p = testing::Params(pb::PAPER, 2);
  const Scene s =
      testing::MakeScene({{0, -20000, 0, 200, 0, 1e9}, {-20000, 8000, 90, 200, 1e9, 8000}});
  const SafetyMetrics m = Fly(p, s, 40, [](int) { return std::vector<double>(4, 0.0); });
  EXPECT_EQ(m.los_events, 1);
  EXPECT_NEAR(m.aircraft_hours, 2 * 40 * 5.0 / 3600, 1e-12);
  EXPECT_NEAR(m.los_per_aircraft_hour(), 9.0, 1e-9);
  EXPECT_NEAR(m.min_separation_m, 8000 / std::sqrt(2.0), 1e-6);
  EXPECT_NEAR(m.min_separation_frac(), 8000 / std::sqrt(2.0) / 9260, 1e-9);
  EXPECT_NEAR(m.flown_m, 80000, 1e-6);
  EXPECT_NEAR(m.progress_m, 80000, 1e-3);
  EXPECT_NEAR(m.extra_path_pct(), 0.0, 1e-5);
  EXPECT_DOUBLE_EQ(m.heading_change_deg(), 0.0);
  EXPECT_DOUBLE_EQ(m.speed_change_mps(), 0.0);
}

TEST(SafetyMetricsTest, EachEntryIntoIntrusionIsOneEvent) {
  // A pair at 20 km, then 8 km (entry), 7 km (still in), 12 km (out), 9 km (entry again):
  // two events; the minimum is 7 km. A third aircraft far away changes nothing.
  const EnvParams p = testing::Params(pb::PAPER, 3);
  auto scene = [](double d) {
    return testing::MakeScene(
        {{0, 0, 0, 200, 0, 1e9}, {d, 0, 0, 200, d, 1e9}, {1e6, 0, 0, 200, 1e6, 1e9}});
  };
  Kinematics k;
  Scene s = scene(20000);
  ComputeKinematics(s, &k);
  SafetyAccumulator acc;
  acc.Begin(p, s, k);
  for (double d : {8000.0, 7000.0, 12000.0, 9000.0}) {
    s = scene(d);
    ComputeKinematics(s, &k);
    acc.Add(s, k);
  }
  EXPECT_EQ(acc.Result().los_events, 2);
  EXPECT_DOUBLE_EQ(acc.Result().min_separation_m, 7000.0);
  // An episode that starts in intrusion counts no entry for the pair it starts with.
  s = scene(5000);
  ComputeKinematics(s, &k);
  acc.Begin(p, s, k);
  acc.Add(s, k);
  EXPECT_EQ(acc.Result().los_events, 0);
}

// Near mid-air collisions: entries closer than the NMAC radius (150 m by default), counted as
// LoS events are; a radius above the separation counts as the separation.
TEST(SafetyMetricsTest, NearMidAirCollisionsAreEntriesInsideTheirRadius) {
  EnvParams p = testing::Params(pb::PAPER, 3);
  auto scene = [](double d) {
    return testing::MakeScene(
        {{0, 0, 0, 200, 0, 1e9}, {d, 0, 0, 200, d, 1e9}, {1e6, 0, 0, 200, 1e6, 1e9}});
  };
  const auto fly = [&](const std::vector<double>& distances) {
    Kinematics k;
    Scene s = scene(distances[0]);
    ComputeKinematics(s, &k);
    SafetyAccumulator acc;
    acc.Begin(p, s, k);
    for (size_t t = 1; t < distances.size(); ++t) {
      s = scene(distances[t]);
      ComputeKinematics(s, &k);
      acc.Add(s, k);
    }
    return acc.Result();
  };
  // 20 km, 140 m (entry), 100 m (in), 151 m (out, still a LoS), 149.9 m (entry): two NMACs in
  // one LoS event; 3 aircraft x 4 steps x 5 s.
  SafetyMetrics m = fly({20000, 140, 100, 151, 149.9});
  EXPECT_DOUBLE_EQ(m.nmac_radius_m, 150.0);
  EXPECT_EQ(m.nmac_events, 2);
  EXPECT_EQ(m.los_events, 1);
  EXPECT_NEAR(m.nmac_per_aircraft_hour(), 2 / (3 * 4 * 5.0 / 3600), 1e-9);
  // Starting inside the radius is no entry.
  EXPECT_EQ(fly({100, 100, 120}).nmac_events, 0);
  p.nmac_radius_m = 500;
  EXPECT_EQ(fly({2000, 400, 600, 450}).nmac_events, 2);
  p.nmac_radius_m = 1e6;  // capped at the separation: every LoS is then an NMAC
  m = fly({20000, 9000, 12000, 8000});
  EXPECT_DOUBLE_EQ(m.nmac_radius_m, p.separation_m);
  EXPECT_EQ(m.nmac_events, m.los_events);
  EXPECT_EQ(m.nmac_events, 2);
}

TEST(SafetyMetricsTest, TurnAndSpeedChangesAndExtraPath) {
  // One aircraft turns 25 deg and speeds up by 10 m/s on the first step, then holds: mean
  // |heading change| = 25 / 20 steps, mean |speed change| = 10 / 20, and with its target 1e9 m
  // away it progresses cos(25 deg) of what it flies: extra path 100 (1 / cos 25 deg - 1) %.
  const EnvParams p = testing::Params(pb::PAPER, 1);
  const Scene s = testing::MakeScene({{0, 0, 0, 200, 0, 1e9}});
  const SafetyMetrics m = Fly(p, s, 20, [](int t) {
    return t == 0 ? std::vector<double>{1.0, 0.2} : std::vector<double>{0.0, 0.0};
  });
  EXPECT_NEAR(m.heading_change_deg(), 25.0 / 20, 1e-9);
  EXPECT_NEAR(m.speed_change_mps(), 10.0 / 20, 1e-9);
  EXPECT_NEAR(m.flown_m, 20 * 210 * 5.0, 1e-6);
  EXPECT_NEAR(m.extra_path_pct(), 100 * (1 / std::cos(25 * M_PI / 180) - 1), 1e-3);
  EXPECT_EQ(m.los_events, 0);
  EXPECT_TRUE(std::isinf(m.min_separation_m));  // one aircraft: no pair
}

TEST(SafetyMetricsTest, AHeadingChangeAcrossNorthIsTheShortWay) {
  // 355 deg -> 5 deg is a 10 deg turn, not 350.
  const EnvParams p = testing::Params(pb::PAPER, 1);
  const Scene s = testing::MakeScene({{0, 0, 355, 200, 0, 1e9}});
  const SafetyMetrics m = Fly(p, s, 1, [](int) { return std::vector<double>{10.0 / 25, 0.0}; });
  EXPECT_NEAR(m.heading_change_deg(), 10.0, 1e-9);
}

}  // namespace
}  // namespace skysep::sim
