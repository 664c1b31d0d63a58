#include "common/sim/observation.h"

#include <algorithm>
#include <numeric>

#include <gtest/gtest.h>

#include "common/sim/rng.h"
#include "common/sim/scenario.h"
#include "tests/common/sim/sim_test_util.h"

namespace skysep::sim {
namespace {

using testing::MakeScene;
using testing::Observe;
using testing::Params;

// Aircraft 0 at the origin heading north; its neighbours at 5, 10 and 20 km.
//   1: (3000, 4000), east, 250 m/s, drift 0
//   2: (0, -10000), south, 220 m/s, target due east: drift -90 deg
//   3: (-20000, 0), west, 240 m/s, target due north: drift +90 deg
Scene FourAircraft() {
  return MakeScene({{0, 0, 0, 200, 0, 100000},
                    {3000, 4000, 90, 250, 103000, 4000},
                    {0, -10000, 180, 220, 10000, -10000},
                    {-20000, 0, 270, 240, -20000, 50000}});
}

void ExpectRow(const std::vector<float>& obs, int width, int row, const std::vector<double>& want) {
  ASSERT_EQ(static_cast<int>(want.size()), width);
  for (int c = 0; c < width; ++c) {
    EXPECT_NEAR(obs[static_cast<size_t>(row * width + c)], want[static_cast<size_t>(c)], 1e-3)
        << "row " << row << " column " << c;
  }
}

TEST(ObservationTest, AbsoluteFnnPaperLayout) {
  const EnvParams p = Params(pb::PAPER, 4);
  ASSERT_EQ(ObsWidth(ObsView::kAbsFnn, p), 19);
  const auto obs = Observe(ObsView::kAbsFnn, p, FourAircraft());
  ExpectRow(obs, 19, 0,
            {0, 0, 0, 200, 200, 0, 1, 3000, 4000, 250, 0, 0, -10000, 0, -220, -20000, 0, -240, 0});
  // Aircraft 2: drift -90 deg; nearest: 0 (10 km), 1 (14.3 km), 3 (22.4 km).
  ExpectRow(obs, 19, 2,
            {0, -10000, 0, -220, 220, -1, 0, 0, 0, 0, 200, 3000, 4000, 250, 0, -20000, 0, -240, 0});
}

TEST(ObservationTest, AbsoluteFnnAtcenvLayout) {
  const EnvParams p = Params(pb::ATCENV, 4);
  ASSERT_EQ(ObsWidth(ObsView::kAbsFnn, p), 18);
  const auto obs = Observe(ObsView::kAbsFnn, p, FourAircraft());
  ExpectRow(obs, 18, 0,
            {0, 1, 0, 3000, 0, -20000, 0, 4000, -10000, 0, 0, 250, 0, -240, 200, 0, -220, 0});
  // Aircraft 3: drift +90 deg; nearest: 0 (20 km), 2 (22.4 km), 1 (23.3 km).
  ExpectRow(obs, 18, 3,
            {1, 0, -20000, 0, 0, 3000, 0, 0, -10000, 4000, -240, 0, 0, 250, 0, 200, -220, 0});
}

TEST(ObservationTest, RelativeFnnPaperIsOwnshipFrameXForwardYLeft) {
  const EnvParams p = Params(pb::PAPER, 4);
  const auto obs = Observe(ObsView::kRelFnn, p, FourAircraft());
  ExpectRow(obs, 18, 0,
            {200, 0, 1, 4000, -3000, -200, -250, 5000, -10000, 0, -420, 0, 10000, 0, 20000, -200,
             240, 20000});
  // Aircraft 1 heads east: aircraft 0 is behind (-3000) and to the right (-4000 left).
  const std::vector<float> row1(obs.begin() + 18, obs.begin() + 23);
  EXPECT_NEAR(row1[0], 250, 1e-3);
  EXPECT_NEAR(obs[18 + 3], -3000, 1e-3);
  EXPECT_NEAR(obs[18 + 4], -4000, 1e-3);
  EXPECT_NEAR(obs[18 + 5], -250, 1e-3);
  EXPECT_NEAR(obs[18 + 6], 200, 1e-3);
  EXPECT_NEAR(obs[18 + 7], 5000, 1e-3);
}

TEST(ObservationTest, RelativeFnnAtcenvIsXRightYForwardGroupedByFeature) {
  const EnvParams p = Params(pb::ATCENV, 4);
  const auto obs = Observe(ObsView::kRelFnn, p, FourAircraft());
  ExpectRow(obs, 18, 0,
            {200, 0, 1, 3000, 0, -20000, 4000, -10000, 0, 250, 0, -240, -200, -420, -200, 5000,
             10000, 20000});
}

TEST(ObservationTest, TokensHoldStateAndTrack) {
  const EnvParams p = Params(pb::PAPER, 4);
  const auto abs = Observe(ObsView::kAbsTokens, p, FourAircraft());
  ExpectRow(abs, 7, 3, {-20000, 0, -240, 0, 240, 1, 0});
  const auto rel = Observe(ObsView::kRelTokens, p, FourAircraft());
  ExpectRow(rel, 8, 2, {0, -10000, 0, -220, 220, -1, 0, M_PI});
}

TEST(ObservationTest, FewerThanThreeOthersPadWithZeros) {
  for (pb::Profile profile : {pb::PAPER, pb::ATCENV}) {
    const EnvParams p = Params(profile, 2);
    const Scene s = MakeScene({{0, 0, 0, 200, 0, 100000}, {3000, 4000, 90, 250, 103000, 4000}});
    const auto obs = Observe(ObsView::kRelFnn, p, s);
    ASSERT_EQ(obs.size(), 36u);
    const auto names = ObsFeatureNames(ObsView::kRelFnn, p);
    for (int c = 0; c < 18; ++c) {
      const bool padded = names[c].rfind("n2.", 0) == 0 || names[c].rfind("n3.", 0) == 0;
      if (padded) {
        EXPECT_EQ(obs[c], 0.0f) << names[c];
      }
    }
    EXPECT_NEAR(obs[p.obs_layout == ObsLayout::kPaper ? 7 : 15], 5000, 1e-3);
    // A lone aircraft still gets a full row.
    const EnvParams p1 = Params(profile, 1);
    const auto lone = Observe(ObsView::kAbsFnn, p1, MakeScene({{1, 2, 0, 200, 1, 1e5}}));
    EXPECT_EQ(lone.size(), static_cast<size_t>(ObsWidth(ObsView::kAbsFnn, p1)));
  }
}

Scene RandomScene(pb::Profile profile, uint64_t seed) {
  const EnvParams p = Params(profile);
  Rng rng(seed);
  return GenerateScenario(p, &rng);
}

TEST(ObservationTest, RelativeObservationIgnoresRotationAndTranslation) {
  for (pb::Profile profile : {pb::PAPER, pb::ATCENV}) {
    const EnvParams p = Params(profile);
    const Scene s = RandomScene(profile, 5);
    const Scene moved = testing::RotateTranslate(s, 73.0, 12345.0, -54321.0);
    const auto a = Observe(ObsView::kRelFnn, p, s);
    const auto b = Observe(ObsView::kRelFnn, p, moved);
    for (size_t c = 0; c < a.size(); ++c) {
      EXPECT_NEAR(a[c], b[c], 1e-5 * std::max(1.0f, std::abs(a[c]))) << c;
    }
    const auto abs_a = Observe(ObsView::kAbsFnn, p, s);
    const auto abs_b = Observe(ObsView::kAbsFnn, p, moved);
    double diff = 0;
    for (size_t c = 0; c < abs_a.size(); ++c)
      diff = std::max(diff, double(std::abs(abs_a[c] - abs_b[c])));
    EXPECT_GT(diff, 1000.0) << "the absolute observation must change";
  }
}

TEST(ObservationTest, ShufflingAircraftPermutesRowsOnly) {
  for (ObsView view : kAllObsViews) {
    const EnvParams p = Params(pb::PAPER);
    const Scene s = RandomScene(pb::PAPER, 9);
    std::vector<int> perm(20);
    std::iota(perm.begin(), perm.end(), 0);
    std::reverse(perm.begin(), perm.end());
    std::swap(perm[3], perm[11]);
    Scene shuffled = s;
    for (int i = 0; i < 20; ++i) {
      shuffled.x[i] = s.x[perm[i]];
      shuffled.y[i] = s.y[perm[i]];
      shuffled.track[i] = s.track[perm[i]];
      shuffled.speed[i] = s.speed[perm[i]];
      shuffled.target_x[i] = s.target_x[perm[i]];
      shuffled.target_y[i] = s.target_y[perm[i]];
    }
    const int w = ObsWidth(view, p);
    const auto a = Observe(view, p, s);
    const auto b = Observe(view, p, shuffled);
    for (int i = 0; i < 20; ++i) {
      for (int c = 0; c < w; ++c) {
        EXPECT_EQ(b[static_cast<size_t>(i * w + c)], a[static_cast<size_t>(perm[i] * w + c)])
            << ObsViewName(view) << " row " << i << " col " << c;
      }
    }
  }
}

TEST(ObservationTest, FeatureNamesMatchWidths) {
  for (pb::Profile profile : {pb::PAPER, pb::ATCENV}) {
    const EnvParams p = Params(profile);
    for (ObsView view : kAllObsViews) {
      EXPECT_EQ(static_cast<int>(ObsFeatureNames(view, p).size()), ObsWidth(view, p));
    }
  }
}

}  // namespace
}  // namespace skysep::sim
