// Whole-config validation: each section's rules plus the rules that span sections.
#pragma once

#include "common/config.h"

namespace skysep::cli {

// Throws Error(kInvalidArgument) listing every violated rule.
void ValidateConfig(const pb::Config& config);

// Defaults, then the file (when not empty), then each `--set` in order, then the profile's
// values for env fields still unset; not yet validated.
// `base` replaces the defaults when given (e.g. a checkpoint's config).
pb::Config BuildConfig(const std::string& file, const std::vector<std::string>& overrides,
                       const pb::Config* base = nullptr);

}  // namespace skysep::cli
