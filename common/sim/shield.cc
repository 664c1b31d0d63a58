#include "common/sim/shield.h"

#include <algorithm>

namespace skysep::sim {

Shield::Shield(const EnvParams& params, const MvpOptions& mvp, double horizon_s)
    : params_(params), mvp_(params, mvp), horizon_s_(horizon_s), margin_(mvp.margin) {}

void Shield::BeginEpisode(const Scene& scene) { mvp_.BeginEpisode(scene); }

void Shield::Apply(const Scene& scene, const Kinematics& kin, std::span<double> actions) {
  const int n = scene.num_aircraft();
  mvp_actions_.assign(actions.size(), 0.0);
  mvp_.Act(scene, kin, mvp_actions_);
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
    for (const size_t c : {static_cast<size_t>(2 * i), static_cast<size_t>(2 * i + 1)}) {
      actions[c] = std::clamp(mvp_actions_[c], -1.0, 1.0);
    }
  }
  overridden_ += static_cast<int64_t>(last_.size());
  decisions_ += n;
}

ShieldPolicy::ShieldPolicy(const EnvParams& params, Policy* learned, const MvpOptions& mvp,
                           double horizon_s)
    : learned_(learned), shield_(params, mvp, horizon_s) {}

void ShieldPolicy::BeginEpisode(const Scene& scene) {
  learned_->BeginEpisode(scene);
  shield_.BeginEpisode(scene);
}

void ShieldPolicy::Act(const Scene& scene, const Kinematics& kin, std::span<double> actions) {
  learned_->Act(scene, kin, actions);
  shield_.Apply(scene, kin, actions);
}

}  // namespace skysep::sim
