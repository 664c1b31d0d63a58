// Whole-config validation: each section's rules plus the rules that span sections.
#pragma once

#include "common/config.h"

namespace skysep::cli {

// Which sections a command uses, and so validates: simulation commands (eval, render,
// normstats, sweep) use run, runtime and env; training uses every section and the rules that
// span them.
enum class ConfigScope { kSimulation, kTraining };

// Throws Error(kInvalidArgument) listing every violated rule of the sections in `scope`.
void ValidateConfig(const pb::Config& config, ConfigScope scope = ConfigScope::kTraining);

// Defaults, then the file (when not empty), then each `--set` in order, then the profile's
// values for env fields still unset; not yet validated.
// `base` replaces the defaults when given (e.g. a checkpoint's config).
pb::Config BuildConfig(const std::string& file, const std::vector<std::string>& overrides,
                       const pb::Config* base = nullptr);

}  // namespace skysep::cli
