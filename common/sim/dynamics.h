// The MDP's transition and reward: pure functions of (params, state, actions).
#pragma once

#include <span>

#include "common/sim/params.h"
#include "common/sim/scene.h"

namespace skysep::sim {

// Advances every aircraft by one step. `actions` holds 2 values per aircraft, row-major:
// heading change and speed change in [-1, 1] (values outside are clipped), mapped to
// +-max_heading_change_rad and +-max_speed_change_mps and applied to the current track and
// speed: track <- (track + dpsi) mod 2 pi, speed <- clip(speed + dv), then straight-line
// propagation over dt with the new track and speed. With params.max_bank_rad > 0 the heading
// change is first held within +-g tan(bank) / speed x dt (BlueSky's bank-limited turn rate). When
// `kin` is given it is filled for the new state, exactly as ComputeKinematics(*scene, kin) would.
void StepDynamics(const EnvParams& params, std::span<const double> actions, Scene* scene,
                  Kinematics* kin = nullptr);

// What one post-step state is worth.
struct StepOutcome {
  double mean_reward = 0;        // mean over aircraft of r_i
  int aircraft_in_conflict = 0;  // aircraft with at least one intruder
  double mean_abs_drift = 0;     // mean over aircraft of |drift|, rad
};

// r_i = drift_weight * |drift_i| + intrusion_weight * (1 if any intruder | number of
// intruders), by profile; an intruder is another aircraft strictly closer than separation_m.
// Writes r_i into `rewards` (size N) and, when not empty, the intruder count into `intruders`.
StepOutcome ComputeRewards(const EnvParams& params, const Kinematics& kin, std::span<float> rewards,
                           std::span<int> intruders = {});

}  // namespace skysep::sim
