// The step record on the wire (pb::StepRecord) and in the replay table: one aircraft is
// kStateFloats float32 columns, in StateColumn order. The one place that knows this layout and
// the one shape rule every reader of a record applies.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "common/sim/scene.h"
#include "proto/wire.pb.h"

namespace skysep::wire {

// Columns of one aircraft in StepRecord.state.
enum StateColumn : int {
  kColX = 0,     // position east, m
  kColY,         // position north, m
  kColTrack,     // rad, compass, [0, 2 pi)
  kColSpeed,     // m/s
  kColTargetX,   // m
  kColTargetY,   // m
  kStateFloats,  // columns per aircraft
};

// Writes `scene` as num_aircraft * kStateFloats floats, and reads it back (n = size / columns).
void PackScene(const sim::Scene& scene, std::span<float> out);
void UnpackScene(std::span<const float> packed, sim::Scene* scene);

// One step record: the scene after `step_index` steps of an episode and, unless it is the
// episode's last state, the actions taken from it and the rewards they got.
struct StepRecordView {
  uint64_t stream = 0;   // actor and env, unique per run
  uint64_t episode = 0;  // per stream
  int32_t step_index = 0;
  int32_t num_aircraft = 0;
  std::span<const float> state;   // num_aircraft * kStateFloats
  std::span<const float> action;  // num_aircraft * 2 in [-1, 1], or empty for a final state
  std::span<const float> reward;  // num_aircraft, or empty
  uint64_t policy_version = 0;
};

// The stream of (actor, env): what links a record to its next state.
inline uint64_t StreamOf(uint32_t actor_id, uint32_t env_id) {
  return (uint64_t{actor_id} << 32) | env_id;
}
// Appends to `batch` the record of `scene` after `step_index` steps of `episode`: with the
// actions taken from it (clamped to [-1, 1]) and the rewards they got, or, for the episode's
// final state, with neither. Every writer of step records builds them here.
pb::StepRecord* AppendRecord(pb::StepBatch* batch, uint32_t actor_id, uint32_t env_id,
                             uint64_t episode, int32_t step_index, uint64_t policy_version,
                             const sim::Scene& scene, std::span<const double> actions = {},
                             std::span<const float> rewards = {});
// A view of `r` (valid while `r` lives).
StepRecordView ViewOf(const pb::StepRecord& r);

// The shape rule: "" when n aircraft come with n * kStateFloats state values and either 2n
// actions and n rewards or (a final state) none of either; else the reason.
std::string CheckShape(int64_t num_aircraft, size_t state, size_t action, size_t reward);

}  // namespace skysep::wire
