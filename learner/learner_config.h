// Rules of the learner section of the config.
#pragma once

#include "common/config.h"

namespace skysep::learner {

void ValidateLearnerConfig(const pb::LearnerConfig& c, ConfigErrors* errors);

}  // namespace skysep::learner
