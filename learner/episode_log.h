// A run's episodes.csv on resume: the rows up to the checkpoint are kept (later episodes are
// trained again) and read back, so progress lines and learning curves cover the whole run.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/sim/metrics.h"

namespace skysep::learner {

// Truncates `path` to its header and first `episodes` rows and returns their reward,
// intrusions and drift_deg columns (found by header name; `episode_steps` fills steps). A
// missing file gives no rows; a header without those columns throws Error(kCorrupt).
std::vector<sim::EpisodeMetrics> TruncateEpisodeLog(const std::string& path, int64_t episodes,
                                                    int episode_steps);

}  // namespace skysep::learner
