#include "common/run_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>

#include <fmt/format.h>

#include "common/error.h"

namespace skysep {

RunLock::RunLock(const std::string& run_dir) {
  std::error_code ec;
  std::filesystem::create_directories(run_dir, ec);
  const std::string path = run_dir + "/" + kRunLockFile;
  fd_ = ::open(path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0600);
  if (fd_ < 0) {
    throw Error(ErrorCode::kIo,
                fmt::format("cannot open the run's lock '{}': {}", path, std::strerror(errno)));
  }
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    char holder[256] = {};
    const ssize_t n = ::pread(fd_, holder, sizeof holder - 1, 0);
    std::string who(holder, n > 0 ? static_cast<size_t>(n) : 0);
    while (!who.empty() && (who.back() == '\n' || who.back() == '\0')) who.pop_back();
    std::string shown;
    for (char c : who) {
      if (c == '\n') {
        shown += ", ";
      } else {
        shown +=
            static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126 ? '?' : c;
      }
    }
    who = shown;
    ::close(fd_);
    fd_ = -1;
    throw Error(ErrorCode::kUnavailable,
                fmt::format("run directory '{}' is in use by another skysep trainer ({}): two "
                            "trainers on one run would interleave its files; stop that one first "
                            "(a resume goes on from its checkpoint), or give another run.run_id",
                            run_dir, who.empty() ? "its pid is not recorded" : who));
  }
  const std::time_t now = std::time(nullptr);
  char utc[32];
  std::strftime(utc, sizeof utc, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  const std::string me = fmt::format("pid {}\nsince {}\n", ::getpid(), utc);
  if (::ftruncate(fd_, 0) == 0) (void)!::pwrite(fd_, me.data(), me.size(), 0);
}

RunLock::~RunLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock
}

}  // namespace skysep
