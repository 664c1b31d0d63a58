// Rules of the replay section of the config.
#pragma once

#include "common/config.h"

namespace skysep::replay {

void ValidateReplayConfig(const pb::ReplayConfig& c, ConfigErrors* errors);

// samples_per_insert with -1 resolved: batch transitions per update / transitions per update
// interval (update_every_env_steps joint steps of num_aircraft aircraft).
double EffectiveSamplesPerInsert(const pb::Config& c);

}  // namespace skysep::replay
