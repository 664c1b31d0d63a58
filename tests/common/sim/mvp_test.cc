// MVP against hand-computed actions: each expected value follows ../shared/spec/mvp.md step by
// step (paper profile: S = 9,260 m, margin 1.05, look-ahead 300 s); the derivation of the first
// case is written out, the others were evaluated with the same formulas outside skysep.
#include "common/sim/mvp.h"

#include <cmath>

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/sim/reference_policies.h"
#include "tests/common/sim/sim_test_util.h"

namespace skysep::sim {
namespace {

using testing::Aircraft;
using testing::MakeScene;
using testing::Params;

constexpr double kMaxHeading = 25.0 * M_PI / 180.0;
constexpr double kMaxSpeed = 50.0;

struct Raw {
  double heading_rad, speed_mps;
};

// Runs one MVP step on `a` (BeginEpisode with the same scene) and returns the raw actions;
// checks that the scaled actions are the raw ones over the env's maxima.
std::vector<Raw> Step(MvpPolicy* mvp, const Scene& s, bool begin = true) {
  Kinematics k;
  ComputeKinematics(s, &k);
  if (begin) mvp->BeginEpisode(s);
  std::vector<double> actions(static_cast<size_t>(2 * s.num_aircraft()));
  mvp->Act(s, k, actions);
  std::vector<Raw> out;
  for (int i = 0; i < s.num_aircraft(); ++i) {
    EXPECT_NEAR(actions[2 * i], mvp->raw_heading(i) / kMaxHeading, 1e-12);
    EXPECT_NEAR(actions[2 * i + 1], mvp->raw_speed(i) / kMaxSpeed, 1e-12);
    out.push_back({mvp->raw_heading(i), mvp->raw_speed(i)});
  }
  return out;
}

TEST(MvpTest, HeadOnTurnsBothAircraftLeftAndSlowsThem) {
  // A flies north at 200 m/s from (0, -20 km), B south from (0, 20 km): dist 40 km, dv = 400,
  // tcpa = 40,000 / 400 = 100 s, dcpa = 0 -> head-on guard: dcpa = 0.1 and the CPA vector
  // turns perpendicular to the line of sight, (dy / dist, -dx / dist) 0.1 = (-0.1, 0) for A.
  // Outside the zone: e = cos(asin(S / 40,000) - asin(0.1 / 40,000)),
  // dv = (S / e - 0.1) (-0.1, 0) / (100 x 0.1), so A's velocity becomes (S / e - 0.1) / 100
  // east of north: new = (95.18, 200); old track 0, new track 25.45 deg; action old - new.
  const EnvParams p = Params(pb::PAPER, 2);
  MvpPolicy mvp(p);
  const auto r =
      Step(&mvp, MakeScene({{0, -20000, 0, 200, 0, 1e6}, {0, 20000, 180, 200, 0, -1e6}}));
  const double e = std::cos(std::asin(9260.0 / 40000) - std::asin(0.1 / 40000));
  const double east = (9260.0 / e - 0.1) / 100.0;
  EXPECT_NEAR(r[0].heading_rad, -std::atan2(east, 200.0), 1e-9);
  EXPECT_NEAR(r[0].heading_rad, -0.4442014492, 1e-9);
  EXPECT_NEAR(r[0].speed_mps, 200.0 - std::hypot(east, 200.0), 1e-9);
  EXPECT_NEAR(r[0].speed_mps, -21.49519622, 1e-7);
  // B sees the mirror image: the same left turn in its own frame.
  EXPECT_NEAR(r[1].heading_rad, -0.4442014492, 1e-9);
  EXPECT_NEAR(r[1].speed_mps, -21.49519622, 1e-7);
}

TEST(MvpTest, CrossingAtRightAngles) {
  // A north from (0, -15 km); B east from (-15 km, 3 km): B passes 3 km ahead of A's track.
  MvpPolicy mvp(Params(pb::PAPER, 2));
  const auto r =
      Step(&mvp, MakeScene({{0, -15000, 0, 200, 0, 1e6}, {-15000, 3000, 90, 200, 1e6, 3000}}));
  EXPECT_NEAR(r[0].heading_rad, -0.2413660569, 1e-9);
  EXPECT_NEAR(r[0].speed_mps, -73.23037199, 1e-7);
  EXPECT_NEAR(r[1].heading_rad, -0.4514882953, 1e-9);
  EXPECT_NEAR(r[1].speed_mps, 50.31104593, 1e-7);
}

TEST(MvpTest, OvertakingAndTheUnwrappedHeadingOfTheLeader) {
  // A at 250 m/s 12 km behind B (200 m/s, 500 m east): tcpa = 12,000 / 50 = 240 s < 300,
  // dcpa = 500 m. B's resolved track lands west of north (344.4 deg), so old - new is
  // 0 - 344.4 deg = -6.01 rad, not +0.27 rad: the code's missing wrap, clipped to -25 deg.
  MvpPolicy mvp(Params(pb::PAPER, 2));
  const auto r = Step(&mvp, MakeScene({{0, 0, 0, 250, 0, 1e6}, {500, 12000, 0, 200, 500, 1e6}}));
  EXPECT_NEAR(r[0].heading_rad, -0.2190024612, 1e-9);
  EXPECT_NEAR(r[0].speed_mps, -6.117453415, 1e-7);
  EXPECT_NEAR(r[1].heading_rad, -6.011832329, 1e-9);
  EXPECT_NEAR(r[1].speed_mps, -7.596122179, 1e-7);
}

TEST(MvpTest, AlreadyInIntrusionUsesTheBareMinimum) {
  // B 6 km east and 2 km behind A, 20 m/s faster: dist 6.3 km < S, tcpa = 100 s,
  // dcpa = 6,000 m, iH = S - dcpa = 3,260 (no margin), dv = iH (-6,000, 0) / (100 x 6,000):
  // A's velocity gains 32.6 m/s east, new track 9.26 deg, action -9.26 deg and -2.64 m/s.
  MvpPolicy mvp(Params(pb::PAPER, 2));
  const auto r = Step(&mvp, MakeScene({{0, 0, 0, 200, 0, 1e6}, {6000, -2000, 0, 220, 6000, 1e6}}));
  EXPECT_NEAR(r[0].heading_rad, -std::atan2(32.6, 200.0), 1e-9);
  EXPECT_NEAR(r[0].speed_mps, 200.0 - std::hypot(32.6, 200.0), 1e-9);
  EXPECT_NEAR(r[1].heading_rad, -6.136074005, 1e-9);
  EXPECT_NEAR(r[1].speed_mps, -2.40224819, 1e-7);
  EXPECT_EQ(mvp.remembered(0), std::vector<int>{1});
}

TEST(MvpTest, AMarginWidensDetectionAndResolutionAlike) {
  // The scene of AlreadyInIntrusionUsesTheBareMinimum with mvp:300:1.1: A resolves to 1.1 S,
  // iH = 10,186 - 6,000 = 4,186 m, so its velocity gains 41.86 m/s east.
  const EnvParams p = Params(pb::PAPER, 2);
  auto policy = MakeReferencePolicy("mvp:300:1.1", 1, p);
  auto* mvp = dynamic_cast<MvpPolicy*>(policy.get());
  ASSERT_NE(mvp, nullptr);
  const auto r = Step(mvp, MakeScene({{0, 0, 0, 200, 0, 1e6}, {6000, -2000, 0, 220, 6000, 1e6}}));
  EXPECT_NEAR(r[0].heading_rad, -std::atan2(41.86, 200.0), 1e-9);
  EXPECT_NEAR(r[0].speed_mps, 200.0 - std::hypot(41.86, 200.0), 1e-9);
  // Detection: a pair whose closest approach is 1.08 S is a conflict at margin 1.1 only
  // (B 10 km ahead-right at 9,999 m lateral offset, flying towards A).
  const Scene s =
      MakeScene({{0, 0, 0, 200, 0, 1e6}, {1.08 * 9260, 30000, 180, 200, 1.08 * 9260, -1e6}});
  MvpPolicy plain(p);
  EXPECT_NEAR(Step(&plain, s)[0].heading_rad, 0.0, 1e-12);
  EXPECT_LT(Step(mvp, s)[0].heading_rad, -1e-3);
}

TEST(MvpTest, NamesGiveTheAuthorsTheMarginAndBlueSkysSettings) {
  const auto plain = ParseMvpName("mvp");
  ASSERT_TRUE(plain.has_value());
  EXPECT_EQ(plain->lookahead_s, 300.0);
  EXPECT_EQ(plain->margin, 1.05);
  EXPECT_EQ(plain->resolution_margin, 1.0);
  const auto longer = ParseMvpName("mvp:600");
  EXPECT_EQ(longer->lookahead_s, 600.0);
  EXPECT_EQ(longer->margin, 1.05);
  EXPECT_EQ(longer->resolution_margin, 1.0);
  const auto wide = ParseMvpName("mvp:120:1.2");
  EXPECT_EQ(wide->lookahead_s, 120.0);
  EXPECT_EQ(wide->margin, 1.2);
  EXPECT_EQ(wide->resolution_margin, 1.2);
  const auto bluesky = ParseMvpName("mvp:bluesky");
  EXPECT_EQ(bluesky->lookahead_s, 300.0);
  EXPECT_EQ(bluesky->margin, 1.0);
  EXPECT_EQ(bluesky->resolution_margin, 1.01);
  EXPECT_FALSE(ParseMvpName("no-drift").has_value());
  for (const char* bad : {"mvp:300:", "mvp:300:0.9", "mvp:300:x", "mvp:300:1.1:2", "mvp::1.1",
                          "mvp:300:nan", "mvp:300:4"}) {
    EXPECT_THROW(ParseMvpName(bad), Error) << bad;
  }
  try {
    ParseMvpName("mvp:300:0.9");
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the MVP margin must be a number in [1, 3]"),
              std::string::npos)
        << e.what();
  }
}

TEST(MvpTest, ThreeAircraftSumEveryConflict) {
  // B and C both inside A's zone, behind it and faster: A's resolution is the sum of both.
  MvpPolicy mvp(Params(pb::PAPER, 3));
  const auto r = Step(&mvp, MakeScene({{0, 0, 0, 200, 0, 1e6},
                                       {6000, -2000, 0, 220, 6000, 1e6},
                                       {-6000, -2500, 0, 210, -6000, 1e6}}));
  EXPECT_NEAR(r[0].heading_rad, -0.09748996355, 1e-9);
  EXPECT_NEAR(r[0].speed_mps, -0.9542077191, 1e-7);
  EXPECT_NEAR(r[1].heading_rad, -6.136074005, 1e-9);
  EXPECT_NEAR(r[2].heading_rad, -0.0620156129, 1e-9);
  EXPECT_NEAR(r[2].speed_mps, -0.4044714354, 1e-7);
  EXPECT_EQ(mvp.remembered(0), (std::vector<int>{1, 2}));
}

TEST(MvpTest, ANorthCrossingGivesAlmostTwoPiBeforeTheClip) {
  // The intrusion case rotated 5 deg anticlockwise: A's track is 355 deg and its resolved
  // track 4.26 deg, so old - new = 350.74 deg = 6.12 rad; the dynamics clip it to +25 deg, a
  // turn toward the intruder (the code's behaviour, reproduced).
  MvpPolicy mvp(Params(pb::PAPER, 2));
  const Scene s = testing::RotateTranslate(
      MakeScene({{0, 0, 0, 200, 0, 1e6}, {6000, -2000, 0, 220, 6000, 1e6}}), -5, 0, 0);
  const auto r = Step(&mvp, s);
  EXPECT_NEAR(r[0].heading_rad, 2 * M_PI - std::atan2(32.6, 200.0), 1e-9);
  EXPECT_NEAR(r[0].heading_rad, 6.121606305, 1e-9);
  EXPECT_NEAR(r[0].speed_mps, -2.639482826, 1e-7);
  EXPECT_NEAR(r[1].heading_rad, 0.1471113021, 1e-9);
}

TEST(MvpTest, PassedConflictsAreForgottenAndTheAircraftSteersBack) {
  // B ahead and faster: in the zone (6.3 km) but diverging (tcpa = -100 s). The conflict is
  // remembered and forgotten in the same step, so A steers back: (drift, optimal - speed).
  MvpPolicy mvp(Params(pb::PAPER, 2));
  const auto r = Step(&mvp, MakeScene({{0, 0, 0, 200, 0, 1e6}, {6000, 2000, 0, 220, 6000, 1e6}}));
  EXPECT_DOUBLE_EQ(r[0].heading_rad, 0.0);
  EXPECT_DOUBLE_EQ(r[0].speed_mps, 0.0);
  EXPECT_TRUE(mvp.remembered(0).empty());

  // Alone, 10 deg right of its target's bearing and 10 m/s below the optimal (initial) speed.
  MvpPolicy alone(Params(pb::PAPER, 1));
  Scene start = MakeScene({{0, 0, 10, 220, 0, 1e6}});
  Kinematics k;
  ComputeKinematics(start, &k);
  alone.BeginEpisode(start);
  Scene now = start;
  now.speed[0] = 210;
  ComputeKinematics(now, &k);
  std::vector<double> a(2);
  alone.Act(now, k, a);
  EXPECT_NEAR(alone.raw_heading(0), -10.0 * M_PI / 180.0, 1e-12);
  EXPECT_NEAR(a[0], -0.4, 1e-12);
  EXPECT_NEAR(alone.raw_speed(0), 10.0, 1e-12);
  EXPECT_NEAR(a[1], 0.2, 1e-12);
}

TEST(MvpTest, RememberedButNoCurrentConflictHoldsCourse) {
  // Step 1: the crossing (conflict, tcpa > 0). Step 2: B is 20 km north, still approaching
  // (tcpa = 125 s) but with dcpa = 14.1 km > S margin: no current conflict, one remembered,
  // so the action is (0, 0), not the steer-back toward A's target (5.6 deg to the right).
  MvpPolicy mvp(Params(pb::PAPER, 2));
  Step(&mvp, MakeScene({{0, -15000, 0, 200, 1e5, 1e6}, {-15000, 3000, 90, 200, 1e6, 3000}}));
  ASSERT_EQ(mvp.remembered(0), std::vector<int>{1});
  const auto r =
      Step(&mvp, MakeScene({{0, -15000, 0, 200, 1e5, 1e6}, {-15000, 20000, 90, 200, 1e6, 20000}}),
           /*begin=*/false);
  EXPECT_NEAR(r[0].heading_rad, 0.0, 1e-12);
  EXPECT_NEAR(r[0].speed_mps, 0.0, 1e-9);
  EXPECT_EQ(mvp.remembered(0), std::vector<int>{1});
  // A new episode forgets it.
  mvp.BeginEpisode(
      MakeScene({{0, -15000, 0, 200, 1e5, 1e6}, {-15000, 20000, 90, 200, 1e6, 20000}}));
  EXPECT_TRUE(mvp.remembered(0).empty());
}

TEST(MvpTest, LookAheadLimitsDetection) {
  // The overtaking conflict is 240 s away: seen with 300 s, not with mvp:200.
  const EnvParams p = Params(pb::PAPER, 2);
  const Scene s = MakeScene({{0, 0, 0, 250, 0, 1e6}, {500, 12000, 0, 200, 500, 1e6}});
  auto near = MakeReferencePolicy("mvp:200", 1, p);
  auto far = MakeReferencePolicy("mvp", 1, p);
  Kinematics k;
  ComputeKinematics(s, &k);
  std::vector<double> a(4), b(4);
  near->BeginEpisode(s);
  far->BeginEpisode(s);
  near->Act(s, k, a);
  far->Act(s, k, b);
  EXPECT_DOUBLE_EQ(a[0], 0.0);  // no conflict, on course, at its optimal speed
  EXPECT_NEAR(b[0], -0.2190024612 / kMaxHeading, 1e-9);
}

TEST(MvpTest, ActWithoutBeginEpisodeAbortsAndBadNamesAreErrors) {
  const EnvParams p = Params(pb::PAPER, 2);
  MvpPolicy mvp(p);
  const Scene s = MakeScene({{0, 0, 0, 250, 0, 1e6}, {500, 12000, 0, 200, 500, 1e6}});
  Kinematics k;
  ComputeKinematics(s, &k);
  std::vector<double> a(4);
  EXPECT_DEATH(mvp.Act(s, k, a), "BeginEpisode");
  for (const char* bad : {"mvp:", "mvp:0", "mvp:-5", "mvp:abc", "mvp:300s", "mvp:inf", "MVP"}) {
    EXPECT_ANY_THROW(MakeReferencePolicy(bad, 1, p)) << bad;
  }
  EXPECT_TRUE(IsReferencePolicy("mvp:1000"));
  EXPECT_TRUE(IsReferencePolicy("mvp"));
  EXPECT_FALSE(IsReferencePolicy("checkpoint:runs/x"));
}

}  // namespace
}  // namespace skysep::sim
