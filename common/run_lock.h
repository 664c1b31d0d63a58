// One process owns a run directory while it trains: the learner (rank 0) holds an exclusive
// lock on run_dir/.run.lock for its lifetime, so a second trainer, or a --resume of a run still
// running, is refused before it writes anything. The OS releases the lock when the process
// ends, however it ends.
#pragma once

#include <string>

namespace skysep {

inline constexpr const char* kRunLockFile = ".run.lock";

class RunLock {
 public:
  // Creates run_dir (and the lock file) when missing. Throws Error(kUnavailable) naming the
  // process that holds the lock, Error(kIo) when the file cannot be opened.
  explicit RunLock(const std::string& run_dir);
  ~RunLock();
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace skysep
