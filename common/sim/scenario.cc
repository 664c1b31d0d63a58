#include "common/sim/scenario.h"

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "common/error.h"

namespace skysep::sim {
namespace {

Vec2 RandomPointInDisc(double radius, Rng* rng) {
  const double alpha = 2.0 * M_PI * rng->Uniform();
  const double r = radius * std::sqrt(rng->Uniform());
  return {r * std::cos(alpha), r * std::sin(alpha)};
}

Vec2 RandomPointInPolygon(const Polygon& p, Rng* rng) {
  double minx = std::numeric_limits<double>::infinity(), maxx = -minx, miny = minx, maxy = -minx;
  for (const Vec2& v : p.vertices) {
    minx = std::min(minx, v.x());
    maxx = std::max(maxx, v.x());
    miny = std::min(miny, v.y());
    maxy = std::max(maxy, v.y());
  }
  while (true) {
    const double x = rng->Uniform(minx, maxx);
    const double y = rng->Uniform(miny, maxy);
    if (StrictlyContains(p, {x, y})) return {x, y};
  }
}

// True when `q` is farther than `margin` (m) inside every edge of the convex polygon.
bool WellInside(const Polygon& p, const Vec2& q, double margin) {
  const auto& v = p.vertices;
  if (v.size() < 3) return false;
  for (size_t i = 0; i < v.size(); ++i) {
    const Vec2& a = v[i];
    const Vec2& b = v[(i + 1) % v.size()];
    const double cross = (b.x() - a.x()) * (q.y() - a.y()) - (b.y() - a.y()) * (q.x() - a.x());
    if (!(cross > margin * (b - a).norm())) return false;
  }
  return true;
}

}  // namespace

Polygon RandomAirspace(const EnvParams& p, Rng* rng) {
  const double factor = 1.0 + p.area_margin;
  const double min_area = p.area_m2 / factor;
  const double radius = std::sqrt(p.area_m2 * factor / M_PI);
  std::vector<Vec2> points;
  for (int i = 0; i < 3; ++i) points.push_back(RandomPointInDisc(radius, rng));
  Polygon hull = ConvexHull(points);
  // A hull of disc points approaches the disc's area, which exceeds min_area: this ends.
  // The hull is that of every point drawn. A new point well inside it leaves it as it is, so
  // the recomputation is skipped (most draws, with the paper's 10 % margin); a point outside
  // or within `margin` of an edge gets it, so that rounding never decides.
  const double margin = 1e-7 * radius;
  while (Area(hull) < min_area) {
    const Vec2 q = RandomPointInDisc(radius, rng);
    points.push_back(q);
    if (!WellInside(hull, q, margin)) hull = ConvexHull(points);
  }
  return hull;
}

int SpawnRejectionBudget(const EnvParams& p) {
  constexpr int64_t kPublishedAircraft = 20;
  const int64_t n = p.num_aircraft;
  if (n <= kPublishedAircraft) return p.spawn_rejections_per_airspace;
  return static_cast<int>((int64_t{p.spawn_rejections_per_airspace} * n + kPublishedAircraft - 1) /
                          kPublishedAircraft);
}

Scene GenerateScenario(const EnvParams& p, Rng* rng) {
  const int n = p.num_aircraft;
  const int budget = SpawnRejectionBudget(p);
  const double d2 = p.spawn_distance_m * p.spawn_distance_m;
  Scene s;
  s.Resize(n);
  for (int attempt = 0; attempt < p.spawn_airspace_attempts; ++attempt) {
    s.airspace = RandomAirspace(p, rng);
    const double perimeter = Perimeter(s.airspace);
    int accepted = 0;
    int rejections = 0;
    while (accepted < n && rejections < budget) {
      const Vec2 pos = RandomPointInPolygon(s.airspace, rng);
      const Vec2 target =
          PointAlongBoundary(s.airspace, rng->Uniform(0.0, perimeter)) * p.target_scale;
      const double speed = rng->Uniform(p.min_speed_mps, p.max_speed_mps);
      bool clear = true;
      for (int j = 0; j < accepted && clear; ++j) {
        const double dx = pos.x() - s.x[j];
        const double dy = pos.y() - s.y[j];
        clear = dx * dx + dy * dy >= d2;
      }
      if (!clear) {
        ++rejections;
        continue;
      }
      s.x[accepted] = pos.x();
      s.y[accepted] = pos.y();
      s.target_x[accepted] = target.x();
      s.target_y[accepted] = target.y();
      s.speed[accepted] = speed;
      s.track[accepted] = Bearing(pos.x(), pos.y(), target.x(), target.y());
      ++accepted;
    }
    if (accepted == n) return s;
  }
  throw Error(
      ErrorCode::kInvalidArgument,
      fmt::format("cannot generate a scenario: {} aircraft at least {:.0f} m apart do not "
                  "fit in an airspace of about {:.0f} km^2 ({} airspaces x {} rejections "
                  "tried); lower env.num_aircraft or env.separation_m, or raise "
                  "env.airspace_area_m2",
                  n, p.spawn_distance_m, p.area_m2 / 1e6, p.spawn_airspace_attempts, budget));
}

}  // namespace skysep::sim
