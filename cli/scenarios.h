// The scenarios command (BlueSky scenario files out and in) and what eval --scenarios shares.
#pragma once

#include <string>

#include "evaluation/evaluation.h"

namespace skysep::cli {

// The scenarios of PATH (a .scn file or a directory of them) as eval's scenario set under
// `params` (its aircraft range widened to theirs), logging what the profile changes: speeds
// outside its range (the dynamics clip them at the first step) and a ZONER other than its
// separation. `origin` is "" (the files' own) or LAT,LON.
evaluation::ScenarioSet ImportedSet(const std::string& path, const std::string& origin,
                                    const sim::EnvParams& params, uint64_t seed);

}  // namespace skysep::cli
