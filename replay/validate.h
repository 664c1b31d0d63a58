// Checks of what arrives on the wire, before it touches the replay table.
#pragma once

#include <cstdint>
#include <string>

#include "proto/wire.pb.h"

namespace skysep::replay {

inline constexpr uint32_t kWireSchemaVersion = 1;

struct RecordLimits {
  int32_t num_aircraft = 20;   // every record of a run has this many aircraft (at most, with
  int32_t min_aircraft = 0;    // mixed traffic: > 0, and records have min_aircraft or more)
  int32_t episode_steps = 150;
  double max_abs_position_m = 1e8;
  double max_speed_mps = 1e4;
};

// "" when `r` is well-formed: known shape, finite values within limits, actions in [-1, 1].
// Otherwise a one-line reason naming the field, the value and the limit.
std::string CheckStepRecord(const pb::StepRecord& r, const RecordLimits& limits);

}  // namespace skysep::replay
