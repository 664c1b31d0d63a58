// BlueSky's MVP (mvp:bluesky) against hand-computed cases: each follows bluesky/traffic/asas
// (statebased.py, mvp.py, pastcpa.py at 22fdf9e3) step by step; paper profile, S = 9,260 m,
// resolution factor 1.01, look-ahead 300 s.
#include "common/sim/mvp_bluesky.h"

#include <cmath>

#include <gtest/gtest.h>

#include "common/sim/reference_policies.h"
#include "tests/common/sim/sim_test_util.h"

namespace skysep::sim {
namespace {

using testing::MakeScene;
using testing::Params;

constexpr double kMaxHeading = 25.0 * M_PI / 180.0;
constexpr double kMaxSpeed = 50.0;

std::vector<double> Step(BlueSkyMvpPolicy* p, const Scene& s, bool begin = true) {
  Kinematics k;
  ComputeKinematics(s, &k);
  if (begin) p->BeginEpisode(s);
  std::vector<double> actions(static_cast<size_t>(2 * s.num_aircraft()));
  p->Act(s, k, actions);
  return actions;
}

TEST(BlueSkyMvpTest, HeadOnPushesBothToTheirLeft) {
  // A north at 200 m/s from (0, -20 km), B south from (0, 20 km). From A: d = (0, 40,000),
  // vrel = (0, -400), tcpa = 100 s, dcpa = 0 -> mvp.py's head-on nudge: dabsH = 10 and
  // dcpa = (dy, -dx) / dist x 10 = (10, 0); rpz_m = 1.01 S < dist, so
  // erratum = cos(asin(rpz_m / dist) - asin(10 / dist)) and dv = (rpz_m / erratum - 10) x
  // (10, 0) / (100 x 10), subtracted from A's velocity: A turns west, B (mirrored) east.
  const EnvParams p = Params(pb::PAPER, 2);
  BlueSkyMvpPolicy mvp(p);
  const Scene s = MakeScene({{0, -20000, 0, 200, 0, 1e6}, {0, 20000, 180, 200, 0, -1e6}});
  const std::vector<double> a = Step(&mvp, s);
  const double rpz = 9260.0 * 1.01;
  const double e = std::cos(std::asin(rpz / 40000) - std::asin(10.0 / 40000));
  const double west = (rpz / e - 10) * 10 / (100.0 * 10);
  EXPECT_TRUE(mvp.resolving(0));
  EXPECT_TRUE(mvp.resolving(1));
  EXPECT_NEAR(mvp.resolution_track(0), 2 * M_PI - std::atan2(west, 200), 1e-12);
  EXPECT_NEAR(mvp.resolution_track(1), M_PI - std::atan2(west, 200), 1e-12);
  EXPECT_NEAR(a[0], -std::atan2(west, 200) / kMaxHeading, 1e-12);
  EXPECT_NEAR(a[2], -std::atan2(west, 200) / kMaxHeading, 1e-12);  // B: also to its left
  EXPECT_NEAR(mvp.resolution_speed(0), std::hypot(west, 200), 1e-9);
  EXPECT_NEAR(a[1], (std::hypot(west, 200) - 200) / kMaxSpeed, 1e-12);
  EXPECT_EQ(mvp.resolution_pairs().size(), 2u);  // (A, B) and (B, A), as BlueSky's resopairs
}

TEST(BlueSkyMvpTest, NoConflictFliesToTheTargetAtTheInitialSpeed) {
  const EnvParams p = Params(pb::PAPER, 2);
  BlueSkyMvpPolicy mvp(p);
  const std::vector<double> a =
      Step(&mvp, MakeScene({{0, 0, 90, 210, 1e6, 0}, {0, 50000, 90, 240, 1e6, 50000}}));
  for (double v : a) EXPECT_EQ(v, 0.0);
  EXPECT_FALSE(mvp.resolving(0));
  // Off its target's bearing, not in conflict: it turns back as far as a step allows.
  BlueSkyMvpPolicy b(p);
  const std::vector<double> c = Step(&b, MakeScene({{0, 0, 80, 210, 1e6, 0}}));
  EXPECT_NEAR(c[0], (10.0 * M_PI / 180) / kMaxHeading, 1e-12);
}

TEST(BlueSkyMvpTest, ConflictsBeyondTheLookAheadAreNotResolved) {
  // Head-on 160 km apart at a closing 400 m/s: the zone is entered after
  // (160,000 - 9,260) / 400 = 377 s > 300 s.
  const EnvParams p = Params(pb::PAPER, 2);
  BlueSkyMvpPolicy mvp(p);
  const std::vector<double> a =
      Step(&mvp, MakeScene({{0, -80000, 0, 200, 0, 1e6}, {0, 80000, 180, 200, 0, -1e6}}));
  EXPECT_FALSE(mvp.resolving(0));
  EXPECT_EQ(a[0], 0.0);
  BlueSkyMvpPolicy q(p, BlueSkyMvpOptions{400.0, 1.01});
  Step(&q, MakeScene({{0, -80000, 0, 200, 0, 1e6}, {0, 80000, 180, 200, 0, -1e6}}));
  EXPECT_TRUE(q.resolving(0));
}

TEST(BlueSkyMvpTest, ResumesPastTheClosestPointOfApproach) {
  const EnvParams p = Params(pb::PAPER, 2);
  BlueSkyMvpPolicy mvp(p);
  // A crossing conflict...
  Step(&mvp, MakeScene({{-20000, 0, 90, 200, 1e6, 0}, {0, -20000, 0, 200, 0, 1e6}}));
  ASSERT_TRUE(mvp.resolving(0));
  // ... then past the CPA and out of loss of separation (diverging, 14 km apart, tracks 90 deg
  // apart): navigation resumes, to the target at the initial speed.
  const Scene later =
      MakeScene({{10000, 1000, 100, 220, 1e6, 0}, {-1000, 10000, 350, 220, 0, 1e6}});
  const std::vector<double> a = Step(&mvp, later, /*begin=*/false);
  EXPECT_FALSE(mvp.resolving(0));
  EXPECT_FALSE(mvp.resolving(1));
  EXPECT_TRUE(mvp.resolution_pairs().empty());
  EXPECT_NEAR(a[0], WrapPi(Bearing(10000, 1000, 1e6, 0) - 100 * M_PI / 180) / kMaxHeading, 1e-12);
  EXPECT_NEAR(a[1], (200.0 - 220.0) / kMaxSpeed, 1e-12);
}

TEST(BlueSkyMvpTest, BouncingPairsStayUnderResolution) {
  const EnvParams p = Params(pb::PAPER, 2);
  BlueSkyMvpPolicy mvp(p);
  // Converging slightly on parallel tracks: in conflict.
  Step(&mvp, MakeScene({{0, 0, 2, 200, 0, 1e6}, {9300, 0, 358, 200, 9300, 1e6}}));
  ASSERT_TRUE(mvp.resolving(0));
  // Diverging (past the CPA), out of loss of separation (9,300 m > S) but within 1.01 S and
  // on tracks 4 deg apart: pastcpa.py's bouncing rule keeps both resolving.
  Step(&mvp, MakeScene({{0, 0, 358, 200, 0, 1e6}, {9300, 0, 2, 200, 9300, 1e6}}), false);
  EXPECT_TRUE(mvp.resolving(0));
  EXPECT_TRUE(mvp.resolving(1));
  // Farther than 1.01 S: released.
  Step(&mvp, MakeScene({{0, 0, 358, 200, 0, 1e6}, {9400, 0, 2, 200, 9400, 1e6}}), false);
  EXPECT_FALSE(mvp.resolving(0));
}

TEST(BlueSkyMvpTest, ResolutionSpeedsStayInTheProfilesRange) {
  const EnvParams p = Params(pb::PAPER, 3);
  BlueSkyMvpPolicy mvp(p);
  Step(&mvp, MakeScene({{0, -12000, 0, 249, 0, 1e6},
                        {0, 12000, 180, 249, 0, -1e6},
                        {-12000, 0, 90, 201, 1e6, 0}}));
  for (int i = 0; i < 3; ++i) {
    EXPECT_GE(mvp.resolution_speed(i), p.min_speed_mps);
    EXPECT_LE(mvp.resolution_speed(i), p.max_speed_mps);
  }
}

TEST(BlueSkyMvpTest, NamedMvpBlueskyBuildsIt) {
  const EnvParams p = Params(pb::PAPER, 2);
  auto policy = MakeReferencePolicy("mvp:bluesky", 1, p);
  EXPECT_NE(dynamic_cast<BlueSkyMvpPolicy*>(policy.get()), nullptr);
  auto params = MakeReferencePolicy("mvp:bluesky-params", 1, p);
  EXPECT_EQ(dynamic_cast<BlueSkyMvpPolicy*>(params.get()), nullptr);
  const auto o = ParseMvpName("mvp:bluesky-params");
  ASSERT_TRUE(o);
  EXPECT_EQ(o->margin, 1.0);
  EXPECT_EQ(o->resolution_margin, 1.01);
}

}  // namespace
}  // namespace skysep::sim
