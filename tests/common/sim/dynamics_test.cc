#include "common/sim/dynamics.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/common/sim/sim_test_util.h"

namespace skysep::sim {
namespace {

using testing::MakeScene;
using testing::Params;

constexpr double kDeg = M_PI / 180.0;

TEST(DynamicsTest, FullActionTurnsAccelerates) {
  const EnvParams p = Params(pb::PAPER, 1);
  Scene s = MakeScene({{1000, 2000, 90, 220, 0, 0}});
  const std::vector<double> a = {0.5, 0.4};  // +12.5 deg, +20 m/s
  StepDynamics(p, a, &s);
  EXPECT_NEAR(s.track[0], 102.5 * kDeg, 1e-12);
  EXPECT_DOUBLE_EQ(s.speed[0], 240.0);
  EXPECT_NEAR(s.x[0], 1000 + 240 * std::sin(102.5 * kDeg) * 5, 1e-9);
  EXPECT_NEAR(s.y[0], 2000 + 240 * std::cos(102.5 * kDeg) * 5, 1e-9);
}

// env.max_bank_deg: BlueSky's turn rate, g tan(bank) / v: at 25 deg and 200 m/s, 1.310 deg/s.
TEST(DynamicsTest, ABankLimitHoldsTheTurnRate) {
  EnvParams p = Params(pb::PAPER, 3);
  p.max_bank_rad = 25 * kDeg;
  Scene s =
      MakeScene({{0, 0, 90, 200, 0, 0}, {0, 50000, 90, 250, 0, 0}, {0, 90000, 90, 200, 0, 0}});
  const std::vector<double> a = {1, 0, -1, 0, 0.01, 0};
  StepDynamics(p, a, &s);
  const double at200 = 9.80665 * std::tan(25 * kDeg) / 200 * 5;
  const double at250 = 9.80665 * std::tan(25 * kDeg) / 250 * 5;
  EXPECT_NEAR(s.track[0], 90 * kDeg + at200, 1e-12);
  EXPECT_NEAR(s.track[1], 90 * kDeg - at250, 1e-12);
  EXPECT_NEAR(at200 / 5 / kDeg, 1.3100, 1e-4);
  EXPECT_NEAR(s.track[2], 90.25 * kDeg, 1e-12);  // a small turn is not touched
}

TEST(DynamicsTest, TrackWrapsAroundNorthBothWays) {
  const EnvParams p = Params(pb::PAPER, 2);
  Scene s = MakeScene({{0, 0, 350, 240, 0, 0}, {0, 50000, 10, 240, 0, 0}});
  const std::vector<double> a = {1, 0, -1, 0};
  StepDynamics(p, a, &s);
  EXPECT_NEAR(s.track[0], 15 * kDeg, 1e-12);
  EXPECT_NEAR(s.track[1], 345 * kDeg, 1e-12);
}

TEST(DynamicsTest, ActionsAndSpeedAreClipped) {
  const EnvParams p = Params(pb::PAPER, 2);
  Scene s = MakeScene({{0, 0, 0, 240, 0, 0}, {0, 50000, 0, 210, 0, 0}});
  const std::vector<double> a = {3, 1, -7, -1};
  StepDynamics(p, a, &s);
  EXPECT_NEAR(s.track[0], 25 * kDeg, 1e-12);
  EXPECT_DOUBLE_EQ(s.speed[0], 250.0);
  EXPECT_NEAR(s.track[1], 335 * kDeg, 1e-12);
  EXPECT_DOUBLE_EQ(s.speed[1], 200.0);
  EXPECT_NEAR(s.x[0], 250 * std::sin(25 * kDeg) * 5, 1e-9);
}

TEST(DynamicsTest, FusedKinematicsEqualComputeKinematicsBitForBit) {
  const EnvParams p = Params(pb::PAPER, 3);
  Scene a = MakeScene({{0, 0, 350, 240, 5e5, 5e5},
                       {9000, 100, 10, 210, -3e5, 1e5},
                       {-4000, 7000, 181, 233, 0, -6e5}});
  Scene b = a;
  const std::vector<double> act = {0.7, -0.2, -1, 1, 0.01, 0.5};
  Kinematics fused, plain;
  StepDynamics(p, act, &a, &fused);
  StepDynamics(p, act, &b);
  ComputeKinematics(b, &plain);
  for (const auto& [x, y] : {std::pair{&fused.vx, &plain.vx},
                             {&fused.vy, &plain.vy},
                             {&fused.drift, &plain.drift},
                             {&fused.sin_drift, &plain.sin_drift},
                             {&fused.cos_drift, &plain.cos_drift}}) {
    for (int i = 0; i < 3; ++i) EXPECT_EQ((*x)[i], (*y)[i]);
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) EXPECT_EQ(fused.near.Distance(i, j), plain.near.Distance(i, j));
  }
}

TEST(DynamicsTest, DriftWrapsIntoPlusMinusPi) {
  // Target bearing 10 deg, track 350 deg: drift +20 deg (target to the right).
  const double tx = 100000 * std::sin(10 * kDeg), ty = 100000 * std::cos(10 * kDeg);
  Scene s = MakeScene({{0, 0, 350, 240, tx, ty}, {0, 0, 20, 240, tx, ty}});
  Kinematics k;
  ComputeKinematics(s, &k);
  EXPECT_NEAR(k.drift[0], 20 * kDeg, 1e-12);
  EXPECT_NEAR(k.drift[1], -10 * kDeg, 1e-12);
}

TEST(RewardTest, DriftTermIsWeightTimesAbsoluteRadians) {
  const EnvParams p = Params(pb::PAPER, 1);
  const double tx = 100000 * std::sin(30 * kDeg), ty = 100000 * std::cos(30 * kDeg);
  Scene s = MakeScene({{0, 0, 0, 240, tx, ty}});
  Kinematics k;
  ComputeKinematics(s, &k);
  std::vector<float> r(1);
  const StepOutcome o = ComputeRewards(p, k, r);
  EXPECT_NEAR(r[0], -0.1 * 30 * kDeg, 1e-7);
  EXPECT_NEAR(o.mean_abs_drift, 30 * kDeg, 1e-12);
  EXPECT_EQ(o.aircraft_in_conflict, 0);
}

// Aircraft flying at their targets (drift 0) so only the intrusion term counts.
Scene Line(const std::vector<double>& xs) {
  std::vector<testing::Aircraft> a;
  for (double x : xs) a.push_back({x, 0, 0, 240, x, 1e6});
  return MakeScene(a);
}

class IntrusionTest : public ::testing::TestWithParam<pb::Profile> {};

TEST_P(IntrusionTest, ExactlyAtSeparationIsNotAnIntrusion) {
  const EnvParams p = Params(GetParam(), 2);
  const double sep = p.separation_m;
  for (const auto& [gap, expect] : {std::pair{sep, 0}, std::pair{std::nextafter(sep, 0.0), 1}}) {
    Kinematics k;
    ComputeKinematics(Line({0, gap}), &k);
    std::vector<float> r(2);
    std::vector<int> n(2);
    const StepOutcome o = ComputeRewards(p, k, r, n);
    EXPECT_EQ(n[0], expect) << gap;
    EXPECT_EQ(o.aircraft_in_conflict, 2 * expect);
    EXPECT_FLOAT_EQ(r[0], -1.0f * expect);
  }
}

TEST_P(IntrusionTest, PenaltyIsBooleanInPaperAndPerIntruderInAtcenv) {
  const EnvParams p = Params(GetParam(), 4);
  const double d = 0.4 * p.separation_m;
  // 0, 1, 2 close together; 3 far away.
  Kinematics k;
  ComputeKinematics(Line({0, d, 2 * d, 100 * d}), &k);
  std::vector<float> r(4);
  std::vector<int> n(4);
  const StepOutcome o = ComputeRewards(p, k, r, n);
  EXPECT_EQ(n[0], 2);  // 2d = 0.8 sep < sep
  EXPECT_EQ(n[1], 2);
  EXPECT_EQ(n[3], 0);
  EXPECT_EQ(o.aircraft_in_conflict, 3);
  const float expected = GetParam() == pb::PAPER ? -1.0f : -2.0f;
  EXPECT_FLOAT_EQ(r[0], expected);
  EXPECT_FLOAT_EQ(r[3], 0.0f);
  EXPECT_NEAR(o.mean_reward, 3 * expected / 4.0, 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Profiles, IntrusionTest, ::testing::Values(pb::PAPER, pb::ATCENV),
                         [](const auto& info) { return std::string(ProfileName(info.param)); });

}  // namespace
}  // namespace skysep::sim
