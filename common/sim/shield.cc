#include "common/sim/shield.h"

#include <algorithm>

namespace skysep::sim {

ShieldPolicy::ShieldPolicy(const EnvParams& params, Policy* learned, MvpPolicy* mvp,
                           double horizon_s, double margin)
    : params_(params), learned_(learned), mvp_(mvp), horizon_s_(horizon_s), margin_(margin) {}

void ShieldPolicy::BeginEpisode(const Scene& scene) {
  learned_->BeginEpisode(scene);
  mvp_->BeginEpisode(scene);
}

void ShieldPolicy::Act(const Scene& scene, const Kinematics& kin, std::span<double> actions) {
  const int n = scene.num_aircraft();
  learned_->Act(scene, kin, actions);
  mvp_actions_.assign(actions.size(), 0.0);
  mvp_->Act(scene, kin, mvp_actions_);
  const double s = params_.separation_m * margin_;
  // No pair farther apart than this can come within s in horizon_s at the fastest closure.
  kin.near.PairsWithin(s + 2 * params_.max_speed_mps * horizon_s_, &pairs_);
  flag_.assign(static_cast<size_t>(n), 0);
  for (const uint64_t pair : pairs_) {
    const auto i = static_cast<Eigen::Index>(pair >> 32);
    const auto j = static_cast<Eigen::Index>(pair & 0xffffffffu);
    const double dx = scene.x[j] - scene.x[i], dy = scene.y[j] - scene.y[i];
    const double dvx = kin.vx[j] - kin.vx[i], dvy = kin.vy[j] - kin.vy[i];
    bool conflict = dx * dx + dy * dy < s * s;
    const double v2 = dvx * dvx + dvy * dvy;
    if (!conflict && v2 > 0) {
      const double tcpa = -(dx * dvx + dy * dvy) / v2;
      if (tcpa > 0 && tcpa < horizon_s_) {
        const double cx = dx + dvx * tcpa, cy = dy + dvy * tcpa;
        conflict = cx * cx + cy * cy < s * s;
      }
    }
    if (conflict) flag_[static_cast<size_t>(i)] = flag_[static_cast<size_t>(j)] = 1;
  }
  last_.clear();
  for (int i = 0; i < n; ++i) {
    if (!flag_[static_cast<size_t>(i)]) continue;
    last_.push_back(i);
    actions[static_cast<size_t>(2 * i)] = mvp_actions_[static_cast<size_t>(2 * i)];
    actions[static_cast<size_t>(2 * i + 1)] = mvp_actions_[static_cast<size_t>(2 * i + 1)];
  }
  overridden_ += static_cast<int64_t>(last_.size());
  decisions_ += n;
}

}  // namespace skysep::sim
