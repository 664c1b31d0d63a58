// Rules of the learner section of the config.
#pragma once

#include "common/config.h"

namespace skysep::learner {

void ValidateLearnerConfig(const pb::LearnerConfig& c, ConfigErrors* errors);

// The factor on the encoder's learning rates after `episodes` episodes (the
// learner.attention_lr_* schedule): 1 without one.
double EncoderLrScale(const pb::LearnerConfig& c, int64_t episodes);

}  // namespace skysep::learner
