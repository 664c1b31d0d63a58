#include "common/sim/mvp.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace skysep::sim {
namespace {

// numpy's degrees(arctan2(x, y)) % 360: a compass angle in [0, 360).
double CompassDeg(double x, double y) {
  double d = std::fmod(std::atan2(x, y) * 180.0 / M_PI, 360.0);
  if (d < 0) d += 360.0;
  return d;
}

// Time to and distance at the closest point of approach of i and j (i != j), the code's way.
double Tcpa(const Scene& scene, const Kinematics& kin, int i, int j, double* dcpa) {
  const double dx = scene.x[i] - scene.x[j];
  const double dy = scene.y[i] - scene.y[j];
  const double dist2 = dx * dx + dy * dy;
  const double dvx = kin.vx[i] - kin.vx[j];
  const double dvy = kin.vy[i] - kin.vy[j];
  double dv2 = dvx * dvx + dvy * dvy;
  if (std::abs(dv2) < 1e-6) dv2 = 1e-6;
  const double tcpa = -(dvx * dx + dvy * dy) / dv2;
  *dcpa = std::sqrt(std::abs(dist2 - tcpa * tcpa * dv2));
  return tcpa;
}

}  // namespace

MvpPolicy::MvpPolicy(const EnvParams& params, MvpOptions options)
    : params_(params), options_(options) {
  SKYSEP_CHECK(options_.lookahead_s > 0 && std::isfinite(options_.lookahead_s),
               "MVP look-ahead must be a positive number of seconds");
  SKYSEP_CHECK(options_.margin > 0 && std::isfinite(options_.margin) &&
                   options_.resolution_margin > 0 && std::isfinite(options_.resolution_margin),
               "MVP margins must be positive");
}

void MvpPolicy::BeginEpisode(const Scene& scene) {
  const int n = scene.num_aircraft();
  optimal_speed_.assign(scene.speed.data(), scene.speed.data() + n);
  past_.assign(static_cast<size_t>(n), {});
}

void MvpPolicy::Act(const Scene& scene, const Kinematics& kin, std::span<double> actions) {
  const int n = scene.num_aircraft();
  SKYSEP_CHECK(static_cast<int>(optimal_speed_.size()) == n,
               "MvpPolicy::Act needs BeginEpisode with this episode's initial scene first");
  SKYSEP_CHECK(actions.size() == static_cast<size_t>(2 * n), "actions must hold 2 per aircraft");
  const double detect = params_.separation_m * options_.margin;
  const double sep = params_.separation_m * options_.resolution_margin;  // what it resolves to
  raw_.resize(2 * static_cast<size_t>(n));
  // A conflict needs dist < detect now, or dcpa < detect within the look-ahead: then
  // dist^2 = dcpa^2 + tcpa^2 dv2 < detect^2 + (lookahead x max(|dv|, 1e-3))^2 (dv2 is clamped
  // at 1e-6 below), and |dv| <= 2 x the fastest speed. Only aircraft that near are candidates;
  // the test below stays the code's.
  const double vmax = n > 0 ? scene.speed.abs().maxCoeff() : 0.0;
  const double reach = detect + options_.lookahead_s * std::max(2 * vmax, 1e-3) + 1.0;
  for (int i = 0; i < n; ++i) {
    double dvx_sum = 0, dvy_sum = 0;
    std::vector<int>& past = past_[static_cast<size_t>(i)];
    kin.near.Within(i, reach, &candidates_);
    for (const int j : candidates_) {
      const double dx = scene.x[i] - scene.x[j];
      const double dy = scene.y[i] - scene.y[j];
      double dcpa;
      const double tcpa = Tcpa(scene, kin, i, j, &dcpa);
      const double dist = std::sqrt(dx * dx + dy * dy);
      const bool conflict =
          (tcpa > 0 && tcpa < options_.lookahead_s && dcpa < detect) || dist < detect;
      if (!conflict) continue;
      const double dvx = kin.vx[i] - kin.vx[j];
      const double dvy = kin.vy[i] - kin.vy[j];
      double dcpa_x = dx + dvx * tcpa;
      double dcpa_y = dy + dvy * tcpa;
      if (std::find(past.begin(), past.end(), j) == past.end()) past.push_back(j);
      const double intrusion = sep - dcpa;  // iH: before the head-on clamp
      if (dcpa <= 0.1) {  // head-on: resolve sideways, perpendicular to the line of sight
        dcpa = 0.1;
        dcpa_x = dy / dist * dcpa;
        dcpa_y = -dx / dist * dcpa;
      }
      double scale;
      if (sep < dist && dcpa < dist) {
        const double e = std::cos(std::asin(sep / dist) - std::asin(dcpa / dist));
        scale = (sep / e - dcpa) / (std::abs(tcpa) * dcpa);
      } else {
        scale = intrusion / (std::abs(tcpa) * dcpa);
      }
      const double ddx = scale * dcpa_x;
      const double ddy = scale * dcpa_y;
      if (!std::isfinite(ddx) || !std::isfinite(ddy)) continue;  // see the header
      dvx_sum -= ddx;
      dvy_sum -= ddy;
    }
    const double new_x = kin.vx[i] + dvx_sum;
    const double new_y = kin.vy[i] + dvy_sum;
    const double old_track = CompassDeg(kin.vx[i], kin.vy[i]);
    const double new_track = CompassDeg(new_x, new_y);
    double heading = (old_track - new_track) * M_PI / 180.0;
    double speed = std::hypot(kin.vx[i], kin.vy[i]) - std::hypot(new_x, new_y);
    std::erase_if(past, [&](int j) {
      double unused;
      return Tcpa(scene, kin, i, j, &unused) < 0;
    });
    if (past.empty()) {
      heading = kin.drift[i];
      speed = optimal_speed_[static_cast<size_t>(i)] - scene.speed[i];
    }
    raw_[2 * static_cast<size_t>(i)] = heading;
    raw_[2 * static_cast<size_t>(i) + 1] = speed;
    actions[2 * static_cast<size_t>(i)] = heading / params_.max_heading_change_rad;
    actions[2 * static_cast<size_t>(i) + 1] = speed / params_.max_speed_change_mps;
  }
}

}  // namespace skysep::sim
