// Rules of the replay section of the config.
#pragma once

#include "common/config.h"

namespace skysep::replay {

void ValidateReplayConfig(const pb::ReplayConfig& c, ConfigErrors* errors);

}  // namespace skysep::replay
