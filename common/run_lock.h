// One process owns a run directory while it trains: the learner (rank 0) holds an exclusive
// lock on run_dir/.run.lock for its lifetime, so a second trainer, or a --resume of a run still
// running, is refused before it writes anything. The OS releases the lock when the process
// ends, however it ends.
#pragma once

#include <string>

namespace skysep {

inline constexpr const char* kRunLockFile = ".run.lock";
// A replay process's own lock (the trainer's learner holds .run.lock): one replay per run.
inline constexpr const char* kReplayLockFile = ".replay.lock";

// Creates a run directory (with its parents) or checks the one there, before anything in it is
// opened: it must be a directory, not a link, owned by this user and writable by no one else,
// and hold no link and no file of another user (a planted episodes.csv, .run.lock or
// checkpoint.skyckpt.tmp pointing elsewhere would otherwise be written through). Throws
// Error(kUnavailable) naming the path, what is wrong and what to do.
void PrepareRunDir(const std::string& run_dir);

class RunLock {
 public:
  // PrepareRunDir, then the lock file `name` (opened without following links). Throws
  // Error(kUnavailable) naming the process that holds the lock, Error(kIo) when the file
  // cannot be opened.
  explicit RunLock(const std::string& run_dir, const char* name = kRunLockFile);
  ~RunLock();
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace skysep
