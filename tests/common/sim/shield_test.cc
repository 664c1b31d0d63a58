// The safety shield (common/sim/shield.h): who flies MVP's resolution, and when.
#include "common/sim/shield.h"

#include <gtest/gtest.h>

#include "tests/common/sim/sim_test_util.h"

namespace skysep::sim {
namespace {

class Constant : public Policy {
 public:
  void Act(const Scene&, const Kinematics&, std::span<double> a) override {
    std::fill(a.begin(), a.end(), 0.5);
  }
};

// A flies north at 200 m/s from (0, -25 km), B south at 200 m/s from (0, 25 km): they meet in
// 125 s (tcpa), dcpa 0. C is 500 km away. With a 120 s horizon nobody is overridden yet; with
// 200 s, A and B fly MVP's resolution, C the learned action.
TEST(ShieldTest, OnlyAircraftHeadingForALossWithinTheHorizonFlyMvp) {
  const EnvParams p = testing::Params(pb::PAPER, 3);
  const Scene s = testing::MakeScene(
      {{0, -25000, 0, 200, 0, 1e6}, {0, 25000, 180, 200, 0, -1e6}, {5e5, 0, 90, 200, 1e7, 0}});
  Kinematics k;
  ComputeKinematics(s, &k);
  std::vector<double> a(6), alone(6);
  for (const double horizon : {120.0, 200.0}) {
    Constant learned;
    ShieldPolicy policy(p, &learned, MvpOptions{3600, 1.15, 1.15}, horizon);
    const Shield& shield = policy.shield();
    policy.BeginEpisode(s);
    policy.Act(s, k, a);
    MvpPolicy reference(p, MvpOptions{3600, 1.15, 1.15});
    reference.BeginEpisode(s);
    reference.Act(s, k, alone);
    EXPECT_EQ(shield.decisions(), 3);
    EXPECT_EQ(a[4], 0.5);  // C: learned
    EXPECT_EQ(a[5], 0.5);
    if (horizon < 125) {
      EXPECT_TRUE(shield.last_overridden().empty());
      EXPECT_EQ(a[0], 0.5);
    } else {
      EXPECT_EQ(shield.last_overridden(), (std::vector<int>{0, 1}));
      EXPECT_EQ(shield.overridden(), 2);
      for (int c = 0; c < 4; ++c) EXPECT_EQ(a[c], std::clamp(alone[c], -1.0, 1.0)) << c;  // MVP's
      EXPECT_NE(a[0], 0.5);
    }
  }
  // Already closer than S x margin: overridden whatever the horizon.
  const Scene near = testing::MakeScene({{0, 0, 0, 200, 0, 1e6}, {9000, 0, 0, 200, 9000, 1e6}});
  ComputeKinematics(near, &k);
  Constant learned;
  ShieldPolicy policy(p, &learned, MvpOptions{3600, 1.15, 1.15}, 1);
  std::vector<double> b(4);
  policy.BeginEpisode(near);
  policy.Act(near, k, b);
  EXPECT_EQ(policy.shield().last_overridden().size(),
            2u);  // 9 km < 1.15 x 9,260 m, parallel tracks
}

}  // namespace
}  // namespace skysep::sim
