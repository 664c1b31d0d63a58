// One episode's states as an EpisodeTrajectory (proto/wire.proto): what actor 0 publishes every
// actor.trajectory_every_episodes episodes for the monitor's airspace view, and what
// `skysep render --out x.json` writes. Frames are every `stride`-th state (the last always kept),
// with stride the smallest that keeps the message within `max_bytes`.
#pragma once

#include <cstddef>
#include <vector>

#include "common/sim/metrics.h"
#include "common/sim/params.h"
#include "common/sim/scene.h"
#include "proto/wire.pb.h"

namespace skysep::actor {

// The most an EpisodeTrajectory message holds (its topic's size limit, runtime/graph.h).
inline constexpr size_t kMaxTrajectoryBytes = size_t{1} << 20;

// `states`: the initial state then one per step, all with the same aircraft. Throws
// Error(kInvalidArgument) for none or a change of aircraft count.
pb::EpisodeTrajectory MakeTrajectory(const sim::EnvParams& params,
                                     const std::vector<sim::Scene>& states,
                                     const sim::EpisodeMetrics& metrics,
                                     size_t max_bytes = kMaxTrajectoryBytes);

}  // namespace skysep::actor
