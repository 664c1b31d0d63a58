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

// events.csv beside episodes.csv: what interrupted or changed a run's course, a row each
// ("episode,event,utc,detail"), marked on learning_curves.png. "resume": the run went on from
// its checkpoint after `episode` episodes; "refill": it did so without its replay table, so the
// learner waited until the table refilled before updating again.
inline constexpr const char* kEventLogFile = "events.csv";

struct RunEvent {
  int64_t episode = 0;
  std::string event;   // "resume" or "refill"
  std::string detail;  // words, no newline
};

// Appends one row to run_dir/events.csv, writing its header first when the file is new (rows
// from two processes of one run interleave whole). Throws Error(kIo).
void AppendRunEvent(const std::string& run_dir, const RunEvent& e);

// run_dir/events.csv's rows in file order; none when there is no file; rows that do not parse
// are skipped.
std::vector<RunEvent> ReadRunEvents(const std::string& run_dir);

}  // namespace skysep::learner
