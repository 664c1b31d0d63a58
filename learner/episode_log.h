// A run's episodes.csv on resume: the rows up to the checkpoint are kept (later episodes are
// trained again) and read back, so progress lines and learning curves cover the whole run.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/sim/metrics.h"

namespace skysep::learner {

// The columns of episodes.csv, one schema for every way of training.
inline constexpr const char* kEpisodeLogHeader =
    "episode,actor,env,policy_version,updates,reward,intrusions,drift_deg,alpha,critic_loss,"
    "wall_s";

// Truncates `path` to its header and first `episodes` rows and returns their reward,
// intrusions and drift_deg columns (found by header name; `episode_steps` fills steps). A last
// row cut short by a crash is dropped. The checkpoint's `episodes` rows must all be there,
// numbered 1, 2, ...: a missing file (with episodes > 0) throws Error(kNotFound), a gap, a cut
// row before others, or a header without those columns Error(kCorrupt), each saying how to go
// on; the file is then left as it was. With `header` given, a file with another header (a run
// written by an older skysep) is refused with Error(kInvalidArgument): rows appended to it
// would not match its columns.
std::vector<sim::EpisodeMetrics> TruncateEpisodeLog(const std::string& path, int64_t episodes,
                                                    int episode_steps,
                                                    const std::string& header = "");

}  // namespace skysep::learner
