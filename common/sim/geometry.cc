#include "common/sim/geometry.h"

#include <algorithm>
#include <cmath>

namespace skysep::sim {
namespace {
double Cross(const Vec2& o, const Vec2& a, const Vec2& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}
}  // namespace

Polygon ConvexHull(std::vector<Vec2> pts) {
  std::sort(pts.begin(), pts.end(), [](const Vec2& a, const Vec2& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  Polygon hull;
  if (pts.size() < 3) {
    hull.vertices = pts;
    return hull;
  }
  std::vector<Vec2> h(2 * pts.size());
  size_t k = 0;
  for (const Vec2& p : pts) {
    while (k >= 2 && Cross(h[k - 2], h[k - 1], p) <= 0) --k;
    h[k++] = p;
  }
  for (size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    const Vec2& p = pts[i - 1];
    while (k >= t && Cross(h[k - 2], h[k - 1], p) <= 0) --k;
    h[k++] = p;
  }
  h.resize(k - 1);
  hull.vertices = std::move(h);
  return hull;
}

double Area(const Polygon& p) {
  const auto& v = p.vertices;
  if (v.size() < 3) return 0.0;
  double twice = 0.0;
  for (size_t i = 0; i < v.size(); ++i) {
    const Vec2& a = v[i];
    const Vec2& b = v[(i + 1) % v.size()];
    twice += a.x() * b.y() - b.x() * a.y();
  }
  return 0.5 * std::abs(twice);
}

double Perimeter(const Polygon& p) {
  double len = 0.0;
  const auto& v = p.vertices;
  for (size_t i = 0; i < v.size(); ++i) len += (v[(i + 1) % v.size()] - v[i]).norm();
  return len;
}

bool StrictlyContains(const Polygon& p, const Vec2& q) {
  const auto& v = p.vertices;
  if (v.size() < 3) return false;
  for (size_t i = 0; i < v.size(); ++i) {
    if (Cross(v[i], v[(i + 1) % v.size()], q) <= 0) return false;
  }
  return true;
}

Vec2 PointAlongBoundary(const Polygon& p, double s) {
  const auto& v = p.vertices;
  for (size_t i = 0; i < v.size(); ++i) {
    const Vec2& a = v[i];
    const Vec2& b = v[(i + 1) % v.size()];
    const double len = (b - a).norm();
    if (s <= len || i + 1 == v.size()) return a + (b - a) * (len > 0 ? std::min(s / len, 1.0) : 0);
    s -= len;
  }
  return v.empty() ? Vec2::Zero() : v.front();
}

double DistanceToBoundary(const Polygon& p, const Vec2& q) {
  double best = INFINITY;
  const auto& v = p.vertices;
  for (size_t i = 0; i < v.size(); ++i) {
    const Vec2& a = v[i];
    const Vec2 ab = v[(i + 1) % v.size()] - a;
    const double t = std::clamp((q - a).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
    best = std::min(best, (a + t * ab - q).norm());
  }
  return best;
}

double Bearing(double from_x, double from_y, double to_x, double to_y) {
  double b = std::atan2(to_x - from_x, to_y - from_y);
  if (b < 0) b += 2.0 * M_PI;
  return b >= 2.0 * M_PI ? 0.0 : b;
}

double WrapPi(double a) {
  if (a > M_PI) return a - 2.0 * M_PI;
  if (a < -M_PI) return a + 2.0 * M_PI;
  return a;
}

}  // namespace skysep::sim
