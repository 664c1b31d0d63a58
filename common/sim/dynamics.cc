#include "common/sim/dynamics.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "common/error.h"

namespace skysep::sim {

void StepDynamics(const EnvParams& p, std::span<const double> actions, Scene* s, Kinematics* kin) {
  const int n = s->num_aircraft();
  SKYSEP_CHECK(actions.size() == static_cast<size_t>(2 * n), "actions must hold 2 per aircraft");
  constexpr double kTwoPi = 2.0 * M_PI;
  constexpr double kG = 9.80665;  // m/s^2, BlueSky's g0
  if (kin != nullptr) {
    kin->sin_track.resize(n);
    kin->cos_track.resize(n);
  }
  for (int i = 0; i < n; ++i) {
    double dpsi = std::clamp(actions[2 * i], -1.0, 1.0) * p.max_heading_change_rad;
    if (p.max_bank_rad > 0) {  // BlueSky's turn rate at the speed flown into the step
      const double most = kG * std::tan(p.max_bank_rad) / s->speed[i] * p.dt_s;
      dpsi = std::clamp(dpsi, -most, most);
    }
    const double dv = std::clamp(actions[2 * i + 1], -1.0, 1.0) * p.max_speed_change_mps;
    double psi = s->track[i] + dpsi;  // |dpsi| <= pi, so one wrap suffices
    if (psi < 0) psi += kTwoPi;
    if (psi >= kTwoPi) psi -= kTwoPi;
    const double v = std::clamp(s->speed[i] + dv, p.min_speed_mps, p.max_speed_mps);
    const double sp = std::sin(psi);
    const double cp = std::cos(psi);
    s->track[i] = psi;
    s->speed[i] = v;
    s->x[i] += v * sp * p.dt_s;
    s->y[i] += v * cp * p.dt_s;
    if (kin != nullptr) {
      kin->sin_track[i] = sp;
      kin->cos_track[i] = cp;
    }
  }
  if (kin != nullptr) ComputeKinematicsFromTrig(*s, kin);
}

StepOutcome ComputeRewards(const EnvParams& p, const Kinematics& k, std::span<float> rewards,
                           std::span<int> intruders) {
  const int n = static_cast<int>(k.drift.size());
  SKYSEP_CHECK(rewards.size() == static_cast<size_t>(n), "rewards must hold one per aircraft");
  StepOutcome out;
  double reward_sum = 0;
  double drift_sum = 0;
  const auto add = [&](int i, int count) {
    const double abs_drift = std::abs(k.drift[i]);
    const double penalty =
        p.intrusion == IntrusionPenalty::kPerIntruder ? count : static_cast<double>(count > 0);
    const double r = p.drift_weight * abs_drift + p.intrusion_weight * penalty;
    rewards[i] = static_cast<float>(r);
    if (!intruders.empty()) intruders[i] = count;
    reward_sum += r;
    drift_sum += abs_drift;
    out.aircraft_in_conflict += count > 0;
  };
  if (k.near.uses_grid()) {
    // Every aircraft's intruders in one pass over the pairs.
    std::vector<int> counts(static_cast<size_t>(n));
    k.near.CountsWithin(p.separation_m, counts.data());
    for (int i = 0; i < n; ++i) add(i, counts[static_cast<size_t>(i)]);
  } else {
    for (int i = 0; i < n; ++i) add(i, k.near.CountWithin(i, p.separation_m));
  }
  out.mean_reward = n > 0 ? reward_sum / n : 0;
  out.mean_abs_drift = n > 0 ? drift_sum / n : 0;
  return out;
}

}  // namespace skysep::sim
