#include "replay/validate.h"

#include <cmath>

#include <fmt/format.h>

#include "replay/scene_buffer.h"

namespace skysep::replay {

std::string CheckStepRecord(const pb::StepRecord& r, const RecordLimits& l) {
  if (l.min_aircraft > 0 && l.min_aircraft < l.num_aircraft) {
    if (r.num_aircraft() < l.min_aircraft || r.num_aircraft() > l.num_aircraft) {
      return fmt::format("num_aircraft = {}: this run has {} to {}", r.num_aircraft(),
                         l.min_aircraft, l.num_aircraft);
    }
  } else if (r.num_aircraft() != l.num_aircraft) {
    return fmt::format("num_aircraft = {}: this run has {}", r.num_aircraft(), l.num_aircraft);
  }
  if (r.step_index() < 0 || r.step_index() > l.episode_steps) {
    return fmt::format("step_index = {}: must be in [0, {}]", r.step_index(), l.episode_steps);
  }
  const int n = r.num_aircraft();
  if (r.state_size() != n * kStateFloats) {
    return fmt::format("state has {} values: must have {}", r.state_size(), n * kStateFloats);
  }
  const bool final_state = r.action_size() == 0;
  if (!final_state && (r.action_size() != 2 * n || r.reward_size() != n)) {
    return fmt::format("action has {} and reward {} values: must have {} and {}", r.action_size(),
                       r.reward_size(), 2 * n, n);
  }
  if (final_state && r.reward_size() != 0) return "reward without action";
  for (int k = 0; k < r.state_size(); ++k) {
    const float v = r.state(k);
    const int c = k % kStateFloats;
    if (!std::isfinite(v)) return fmt::format("state[{}] = {}: must be finite", k, v);
    if ((c == 0 || c == 1 || c == 4 || c == 5) && std::abs(v) > l.max_abs_position_m) {
      return fmt::format("state[{}] = {}: |position| must be <= {} m", k, v, l.max_abs_position_m);
    }
    if (c == 2 && (v < 0 || v > 2 * M_PI + 1e-3)) {
      return fmt::format("state[{}] = {}: track must be in [0, 2 pi]", k, v);
    }
    if (c == 3 && (v < 0 || v > l.max_speed_mps)) {
      return fmt::format("state[{}] = {}: speed must be in [0, {}] m/s", k, v, l.max_speed_mps);
    }
  }
  for (int k = 0; k < r.action_size(); ++k) {
    const float v = r.action(k);
    if (!(v >= -1.f && v <= 1.f)) return fmt::format("action[{}] = {}: must be in [-1, 1]", k, v);
  }
  for (int k = 0; k < r.reward_size(); ++k) {
    if (!std::isfinite(r.reward(k))) return fmt::format("reward[{}] = {}: must be finite", k, r.reward(k));
  }
  return "";
}

}  // namespace skysep::replay
