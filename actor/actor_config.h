// Rules of the actor section of the config.
#pragma once

#include "common/config.h"

namespace skysep::actor {

void ValidateActorConfig(const pb::ActorConfig& c, ConfigErrors* errors);

}  // namespace skysep::actor
