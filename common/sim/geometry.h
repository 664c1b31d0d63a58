// Planar geometry of the airspace, in metres: x east, y north.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace skysep::sim {

using Vec2 = Eigen::Vector2d;

// A convex polygon, vertices counter-clockwise, no repeated first vertex.
struct Polygon {
  std::vector<Vec2> vertices;
};

// Convex hull (Andrew's monotone chain), counter-clockwise; collinear points dropped.
Polygon ConvexHull(std::vector<Vec2> points);
// Area, m^2 (0 for fewer than 3 vertices).
double Area(const Polygon& p);
// Boundary length, m.
double Perimeter(const Polygon& p);
// True when `q` lies strictly inside the convex polygon (points on an edge are outside).
bool StrictlyContains(const Polygon& p, const Vec2& q);
// The boundary point at arc length `s` from the first vertex, counter-clockwise,
// s in [0, Perimeter(p)].
Vec2 PointAlongBoundary(const Polygon& p, double s);
// Distance from `q` to the polygon's boundary, m.
double DistanceToBoundary(const Polygon& p, const Vec2& q);

// Compass bearing from `from` to `to`: 0 = north, clockwise, in [0, 2 pi).
double Bearing(double from_x, double from_y, double to_x, double to_y);
// Wraps an angle once into [-pi, pi] (inputs in (-2 pi, 2 pi)).
double WrapPi(double a);

}  // namespace skysep::sim
