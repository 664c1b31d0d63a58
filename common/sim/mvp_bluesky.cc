#include "common/sim/mvp_bluesky.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "common/error.h"
#include "common/sim/geometry.h"

namespace skysep::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

// pastcpa.py's anglediff: the smallest signed difference of two compass angles, degrees.
double AngleDiffDeg(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d > 180) d -= 360;
  if (d < -180) d += 360;
  return d;
}

}  // namespace

BlueSkyMvpPolicy::BlueSkyMvpPolicy(const EnvParams& params, BlueSkyMvpOptions options)
    : params_(params), options_(options) {
  SKYSEP_CHECK(options_.lookahead_s > 0 && std::isfinite(options_.lookahead_s),
               "BlueSky MVP look-ahead must be a positive number of seconds");
  SKYSEP_CHECK(options_.resolution_factor > 0 && std::isfinite(options_.resolution_factor),
               "BlueSky MVP resolution factor must be positive");
}

void BlueSkyMvpPolicy::BeginEpisode(const Scene& scene) {
  const size_t n = static_cast<size_t>(scene.num_aircraft());
  initial_speed_.assign(scene.speed.data(), scene.speed.data() + n);
  track_.assign(scene.track.data(), scene.track.data() + n);
  speed_ = initial_speed_;
  active_.assign(n, false);
  pairs_.clear();
}

void BlueSkyMvpPolicy::Act(const Scene& scene, const Kinematics& kin, std::span<double> actions) {
  const int n = scene.num_aircraft();
  SKYSEP_CHECK(static_cast<int>(initial_speed_.size()) == n,
               "BlueSkyMvpPolicy::Act needs BeginEpisode with this episode's initial scene first");
  SKYSEP_CHECK(actions.size() == static_cast<size_t>(2 * n), "actions must hold 2 per aircraft");
  const double s = params_.separation_m;
  const double r2 = s * s;
  const double rpz_m = s * options_.resolution_factor;
  std::vector<double> dvx(static_cast<size_t>(n), 0.0), dvy(static_cast<size_t>(n), 0.0);
  std::vector<std::pair<int, int>> conflicts;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      // statebased.py: j relative to i.
      const double dx = scene.x[j] - scene.x[i], dy = scene.y[j] - scene.y[i];
      const double dist = std::hypot(dx, dy);
      const double du = kin.vx[j] - kin.vx[i], dv = kin.vy[j] - kin.vy[i];
      double dv2 = du * du + dv * dv;
      if (std::abs(dv2) < 1e-6) dv2 = 1e-6;
      const double vrel = std::sqrt(dv2);
      const double tcpa = -(du * dx + dv * dy) / dv2;
      const double dcpa2 = std::abs(dist * dist - tcpa * tcpa * dv2);
      if (!(dcpa2 < r2)) continue;
      const double dtinhor = std::sqrt(std::max(0.0, r2 - dcpa2)) / vrel;
      const double tin = tcpa - dtinhor, tout = tcpa + dtinhor;
      if (!(tout > 0.0 && tin < options_.lookahead_s)) continue;
      conflicts.push_back({i, j});
      // mvp.py MVP(): the horizontal push of the CPA out to rpz_m.
      double cx = dx + du * tcpa, cy = dy + dv * tcpa;
      double dabs = std::hypot(cx, cy);
      const double ih = rpz_m - dabs;
      if (dabs <= 10.0) {
        dabs = 10.0;
        cx = dy / dist * dabs;
        cy = -dx / dist * dabs;
      }
      double f;
      if (rpz_m < dist && dabs < dist) {
        const double erratum = std::cos(std::asin(rpz_m / dist) - std::asin(dabs / dist));
        f = (rpz_m / erratum - dabs) / (std::abs(tcpa) * dabs);
      } else {
        f = ih / (std::abs(tcpa) * dabs);
      }
      // tcpa = 0 (or dist = 0) would make BlueSky's arrays NaN: such a pair adds nothing.
      if (!std::isfinite(f * cx) || !std::isfinite(f * cy)) continue;
      dvx[static_cast<size_t>(i)] -= f * cx;
      dvy[static_cast<size_t>(i)] -= f * cy;
    }
  }
  // resolution.py: resolve() runs only while a conflict exists, and sets every aircraft's.
  if (!conflicts.empty()) {
    for (int i = 0; i < n; ++i) {
      const size_t u = static_cast<size_t>(i);
      const double vx = kin.vx[i] + dvx[u], vy = kin.vy[i] + dvy[u];
      double t = std::fmod(std::atan2(vx, vy), 2 * M_PI);
      if (t < 0) t += 2 * M_PI;
      track_[u] = t;
      speed_[u] = std::clamp(std::hypot(vx, vy), params_.min_speed_mps, params_.max_speed_mps);
    }
  }
  // pastcpa.py: resume navigation past the CPA.
  pairs_.insert(conflicts.begin(), conflicts.end());
  std::map<int, bool> change;
  for (auto it = pairs_.begin(); it != pairs_.end();) {
    const auto [i, j] = *it;
    const double dx = scene.x[j] - scene.x[i], dy = scene.y[j] - scene.y[i];
    const bool past_cpa = dx * (kin.vx[j] - kin.vx[i]) + dy * (kin.vy[j] - kin.vy[i]) > 0.0;
    const double hdist = std::hypot(dx, dy);
    const bool hor_los = hdist < s;
    const bool bouncing =
        std::abs(AngleDiffDeg(scene.track[i] / kDeg, scene.track[j] / kDeg)) < 30.0 &&
        hdist < rpz_m;
    if (!past_cpa || hor_los || bouncing) {
      change[i] = true;
      ++it;
    } else {
      change.emplace(i, false);  // keeps a true from another of i's pairs
      it = pairs_.erase(it);
    }
  }
  for (const auto& [i, on] : change) active_[static_cast<size_t>(i)] = on;

  for (int i = 0; i < n; ++i) {
    const size_t u = static_cast<size_t>(i);
    const double track =
        active_[u] ? track_[u]
                   : Bearing(scene.x[i], scene.y[i], scene.target_x[i], scene.target_y[i]);
    const double speed = active_[u] ? speed_[u] : initial_speed_[u];
    actions[2 * u] = WrapPi(track - scene.track[i]) / params_.max_heading_change_rad;
    actions[2 * u + 1] = (speed - scene.speed[i]) / params_.max_speed_change_mps;
  }
}

}  // namespace skysep::sim
