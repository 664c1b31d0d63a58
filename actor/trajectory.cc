#include "actor/trajectory.h"

#include <algorithm>

#include <fmt/format.h>

#include "common/error.h"

namespace skysep::actor {

pb::EpisodeTrajectory MakeTrajectory(const sim::EnvParams& params,
                                     const std::vector<sim::Scene>& states,
                                     const sim::EpisodeMetrics& metrics, size_t max_bytes) {
  if (states.empty()) throw Error(ErrorCode::kInvalidArgument, "a trajectory needs a state");
  const int n = states.front().num_aircraft();
  for (const sim::Scene& s : states) {
    if (s.num_aircraft() != n) {
      throw Error(
          ErrorCode::kInvalidArgument,
          fmt::format("a trajectory's states have {} and {} aircraft", n, s.num_aircraft()));
    }
  }
  // About 9 bytes per aircraft and frame (two floats, a flag) plus the fixed part.
  const size_t fixed =
      1024 + 8 * (states.front().airspace.vertices.size() + static_cast<size_t>(n));
  const size_t per_frame = 9 * static_cast<size_t>(n) + 4;
  const size_t room = max_bytes > fixed + per_frame ? (max_bytes - fixed) / per_frame : 1;
  const size_t stride =
      std::max<size_t>(1, (states.size() + room - 1) / std::max<size_t>(1, room - 1));
  std::vector<size_t> picked;
  for (size_t i = 0; i < states.size(); i += stride) picked.push_back(i);
  if (picked.back() != states.size() - 1) picked.push_back(states.size() - 1);

  pb::EpisodeTrajectory t;
  t.set_num_aircraft(n);
  t.set_frames(static_cast<int32_t>(picked.size()));
  t.set_dt_s(params.dt_s * static_cast<double>(stride));
  t.set_separation_m(params.separation_m);
  for (const sim::Vec2& v : states.front().airspace.vertices) {
    t.add_airspace_xy(static_cast<float>(v.x()));
    t.add_airspace_xy(static_cast<float>(v.y()));
  }
  for (int i = 0; i < n; ++i) {
    t.add_target_xy(static_cast<float>(states.front().target_x[i]));
    t.add_target_xy(static_cast<float>(states.front().target_y[i]));
  }
  std::string conflict;
  conflict.reserve(picked.size() * static_cast<size_t>(n));
  const double sep2 = params.separation_m * params.separation_m;
  for (size_t k : picked) {
    const sim::Scene& s = states[k];
    for (int i = 0; i < n; ++i) {
      t.add_xy(static_cast<float>(s.x[i]));
      t.add_xy(static_cast<float>(s.y[i]));
      bool close = false;
      for (int j = 0; j < n && !close; ++j) {
        if (j == i) continue;
        const double dx = s.x[i] - s.x[j], dy = s.y[i] - s.y[j];
        close = dx * dx + dy * dy < sep2;
      }
      conflict.push_back(close ? 1 : 0);
    }
  }
  t.set_conflict(std::move(conflict));
  t.set_reward(metrics.reward);
  t.set_intrusions(metrics.intrusions);
  t.set_drift_deg(metrics.drift_deg);
  return t;
}

}  // namespace skysep::actor
