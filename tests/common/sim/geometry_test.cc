#include "common/sim/geometry.h"

#include <cmath>

#include <gtest/gtest.h>

namespace skysep::sim {
namespace {

TEST(GeometryTest, HullOfSquareWithInteriorPointsHasSquareArea) {
  const Polygon p = ConvexHull({{0, 0}, {2, 0}, {2, 2}, {0, 2}, {1, 1}, {0.5, 1.5}, {1, 0}});
  EXPECT_EQ(p.vertices.size(), 4u) << "interior and collinear points are dropped";
  EXPECT_DOUBLE_EQ(Area(p), 4.0);
  EXPECT_DOUBLE_EQ(Perimeter(p), 8.0);
}

TEST(GeometryTest, TriangleArea) {
  EXPECT_DOUBLE_EQ(Area(ConvexHull({{0, 0}, {4, 0}, {0, 3}})), 6.0);
  EXPECT_DOUBLE_EQ(Area(ConvexHull({{0, 0}, {1, 1}})), 0.0);
}

TEST(GeometryTest, ContainmentIsStrict) {
  const Polygon p = ConvexHull({{0, 0}, {2, 0}, {2, 2}, {0, 2}});
  EXPECT_TRUE(StrictlyContains(p, {1, 1}));
  EXPECT_FALSE(StrictlyContains(p, {2, 1})) << "on an edge";
  EXPECT_FALSE(StrictlyContains(p, {0, 0})) << "on a vertex";
  EXPECT_FALSE(StrictlyContains(p, {3, 1}));
}

TEST(GeometryTest, PointAlongBoundaryWalksTheEdges) {
  const Polygon p = ConvexHull({{0, 0}, {2, 0}, {2, 2}, {0, 2}});
  const Vec2 start = p.vertices[0];
  EXPECT_TRUE(PointAlongBoundary(p, 0).isApprox(start));
  EXPECT_TRUE(PointAlongBoundary(p, 8).isApprox(start));
  for (double s : {0.3, 1.0, 2.5, 4.0, 7.9}) {
    EXPECT_NEAR(DistanceToBoundary(p, PointAlongBoundary(p, s)), 0.0, 1e-12) << s;
  }
  // Counter-clockwise from (0, 0): 3 units along = (2, 1).
  EXPECT_TRUE(PointAlongBoundary(p, 3).isApprox(Vec2(2, 1)));
}

TEST(GeometryTest, BearingIsCompass) {
  EXPECT_DOUBLE_EQ(Bearing(0, 0, 0, 1), 0.0);
  EXPECT_DOUBLE_EQ(Bearing(0, 0, 1, 0), M_PI / 2);
  EXPECT_DOUBLE_EQ(Bearing(0, 0, 0, -1), M_PI);
  EXPECT_DOUBLE_EQ(Bearing(0, 0, -1, 0), 3 * M_PI / 2);
  EXPECT_NEAR(Bearing(5, 5, 6, 6), M_PI / 4, 1e-15);
}

TEST(GeometryTest, WrapPiWrapsOnce) {
  EXPECT_NEAR(WrapPi(3 * M_PI / 2), -M_PI / 2, 1e-15);
  EXPECT_NEAR(WrapPi(-3 * M_PI / 2), M_PI / 2, 1e-15);
  EXPECT_DOUBLE_EQ(WrapPi(0.5), 0.5);
}

}  // namespace
}  // namespace skysep::sim
