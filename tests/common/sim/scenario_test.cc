#include "common/sim/scenario.h"

#include <cmath>

#include <gtest/gtest.h>

#include "common/error.h"
#include "tests/common/sim/sim_test_util.h"

namespace skysep::sim {
namespace {

using testing::Params;

class ScenarioTest : public ::testing::TestWithParam<pb::Profile> {};

TEST_P(ScenarioTest, AirspaceAreaLiesInTheMarginBand) {
  const EnvParams p = Params(GetParam());
  Rng rng(3);
  for (int k = 0; k < 200; ++k) {
    const double a = Area(RandomAirspace(p, &rng));
    EXPECT_GE(a, p.area_m2 / (1 + p.area_margin));
    EXPECT_LT(a, p.area_m2 * (1 + p.area_margin));
  }
}

TEST_P(ScenarioTest, SpawnsRespectSeparationTargetsSpeedsAndTracks) {
  const EnvParams p = Params(GetParam());
  Rng rng(11);
  for (int k = 0; k < 100; ++k) {
    const Scene s = GenerateScenario(p, &rng);
    ASSERT_EQ(s.num_aircraft(), 20);
    for (int i = 0; i < s.num_aircraft(); ++i) {
      EXPECT_TRUE(StrictlyContains(s.airspace, {s.x[i], s.y[i]}));
      for (int j = i + 1; j < s.num_aircraft(); ++j) {
        EXPECT_GE(std::hypot(s.x[i] - s.x[j], s.y[i] - s.y[j]), p.spawn_distance_m);
      }
      // The target is a boundary point scaled by 10 about the origin.
      const Vec2 on_boundary(s.target_x[i] / 10.0, s.target_y[i] / 10.0);
      EXPECT_LT(DistanceToBoundary(s.airspace, on_boundary), 1e-6);
      EXPECT_GE(s.speed[i], 200.0);
      EXPECT_LE(s.speed[i], 250.0);
      EXPECT_DOUBLE_EQ(s.track[i], Bearing(s.x[i], s.y[i], s.target_x[i], s.target_y[i]));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Profiles, ScenarioTest, ::testing::Values(pb::PAPER, pb::ATCENV),
                         [](const auto& info) { return std::string(ProfileName(info.param)); });

// The airspace is the hull of every disc point drawn until its area reaches the minimum, as the
// published code draws it, recomputed after every draw: the same polygon, vertex for vertex,
// and the same RNG state after it, whatever draws RandomAirspace skips recomputing for.
TEST_P(ScenarioTest, AirspaceIsTheHullOfEveryPointDrawn) {
  const EnvParams p = Params(GetParam(), 20);
  const double factor = 1.0 + p.area_margin;
  const double min_area = p.area_m2 / factor, radius = std::sqrt(p.area_m2 * factor / M_PI);
  for (uint64_t seed = 0; seed < 300; ++seed) {
    Rng rng(seed), ref_rng(seed);
    const Polygon got = RandomAirspace(p, &rng);
    std::vector<Vec2> points;
    Polygon want;
    do {
      const double alpha = 2.0 * M_PI * ref_rng.Uniform();
      const double r = radius * std::sqrt(ref_rng.Uniform());
      points.push_back({r * std::cos(alpha), r * std::sin(alpha)});
      if (points.size() >= 3) want = ConvexHull(points);
    } while (points.size() < 3 || Area(want) < min_area);
    ASSERT_EQ(got.vertices.size(), want.vertices.size()) << "seed " << seed;
    for (size_t k = 0; k < want.vertices.size(); ++k) {
      ASSERT_EQ(got.vertices[k], want.vertices[k]) << "seed " << seed << " vertex " << k;
    }
    EXPECT_EQ(rng.Uniform(), ref_rng.Uniform()) << "seed " << seed;
  }
}

// At the training density (the area grown with N), a thousand aircraft fit as twenty do: the
// rejection budget grows with N (with the published code's 250 for any N, about 580 rejections
// are expected at N = 1,000 and nearly every airspace ran out).
TEST_P(ScenarioTest, AThousandAircraftFitAtTheTrainingDensity) {
  EnvParams p = Params(GetParam(), 1000);
  p.area_m2 *= 1000.0 / 20.0;
  EXPECT_EQ(SpawnRejectionBudget(p), 12500);
  Rng rng(5);
  for (int k = 0; k < 3; ++k) {
    const Scene s = GenerateScenario(p, &rng);
    ASSERT_EQ(s.num_aircraft(), 1000);
    double closest = 1e300;
    for (int i = 0; i < s.num_aircraft(); ++i) {
      ASSERT_TRUE(StrictlyContains(s.airspace, {s.x[i], s.y[i]}));
      for (int j = i + 1; j < s.num_aircraft(); ++j) {
        closest = std::min(closest, std::hypot(s.x[i] - s.x[j], s.y[i] - s.y[j]));
      }
    }
    EXPECT_GE(closest, p.spawn_distance_m);
  }
}

TEST(ScenarioErrorTest, TheRejectionBudgetIsThePublishedOneUpTo20Aircraft) {
  for (const int n : {1, 10, 20}) EXPECT_EQ(SpawnRejectionBudget(Params(pb::ATCENV, n)), 250) << n;
  EXPECT_EQ(SpawnRejectionBudget(Params(pb::ATCENV, 21)), 263);  // ceil(250 * 21 / 20)
  EXPECT_EQ(SpawnRejectionBudget(Params(pb::PAPER, 40)), 500);
}

TEST(ScenarioErrorTest, TooManyAircraftGiveAClearError) {
  EnvParams p = Params(pb::PAPER, 400);
  Rng rng(1);
  try {
    GenerateScenario(p, &rng);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("400 aircraft at least 9260 m apart"), std::string::npos)
        << e.what();
  }
}

TEST(ScenarioErrorTest, SeparationIsTheProfilesUnlessSet) {
  EXPECT_DOUBLE_EQ(Params(pb::PAPER).separation_m, 9260.0);
  EXPECT_DOUBLE_EQ(Params(pb::ATCENV).separation_m, 10000.0);
  EXPECT_DOUBLE_EQ(Params(pb::PAPER).area_margin, 0.10);
  EXPECT_DOUBLE_EQ(Params(pb::ATCENV).area_margin, 0.25);
  pb::EnvConfig c;
  c.set_separation_m(5000);
  const EnvParams p = ResolveEnvParams(c);
  EXPECT_DOUBLE_EQ(p.separation_m, 5000.0);
  EXPECT_DOUBLE_EQ(p.spawn_distance_m, 5000.0);
}

std::string EnvConfigError(const pb::EnvConfig& c) {
  try {
    ResolveEnvParams(c);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    return e.what();
  }
  return "";
}

TEST(ScenarioErrorTest, InvalidParametersNameTheField) {
  pb::EnvConfig c;
  c.set_num_aircraft(0);
  EXPECT_NE(EnvConfigError(c).find("env.num_aircraft = 0: must be in [1, 1000]"),
            std::string::npos);
  c = pb::EnvConfig();
  c.set_airspace_area_m2(0);
  EXPECT_NE(EnvConfigError(c).find("env.airspace_area_m2 = 0"), std::string::npos);
  c = pb::EnvConfig();
  c.set_separation_m(0);
  EXPECT_NE(EnvConfigError(c).find("env.separation_m = 0: must be in (0, 1e6] m"),
            std::string::npos);
  c = pb::EnvConfig();
  c.set_separation_m(-5);
  EXPECT_NE(EnvConfigError(c).find("env.separation_m = -5"), std::string::npos);
  c = pb::EnvConfig();
  c.set_episode_steps(0);
  EXPECT_NE(EnvConfigError(c).find("env.episode_steps = 0"), std::string::npos);
}

}  // namespace
}  // namespace skysep::sim
