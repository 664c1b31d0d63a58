// A replay table on disk, for resuming a run with the experience it had: the SceneBuffer's
// sections plus whatever its owner adds (the service's rate-limiter counts, the trainer's step
// count), in one checksummed file (common/checkpoint_file.h). Torch-free.
#pragma once

#include <string>

#include "common/checkpoint_file.h"
#include "replay/scene_buffer.h"

namespace skysep::replay {

// File name of a run's replay table, in its run directory.
inline constexpr const char* kTableFile = "replay_table.skyrt";

// Writes atomically; throws Error(kIo).
void WriteTableFile(const std::string& path, const SceneBuffer& buffer, Sections extra);

// Restores `buffer` from `path` and returns the file's other sections. Throws Error(kNotFound,
// kIo, kCorrupt or kInvalidArgument for another shape) naming the file and saying how to go on
// without it; `buffer` is unchanged then.
Sections ReadTableFile(const std::string& path, SceneBuffer* buffer);

}  // namespace skysep::replay
