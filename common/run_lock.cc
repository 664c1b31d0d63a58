#include "common/run_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>

#include <fmt/format.h>

#include "common/error.h"

namespace skysep {

void PrepareRunDir(const std::string& run_dir) {
  std::error_code ec;
  // Made here: this user's alone, whatever the umask.
  if (std::filesystem::create_directories(run_dir, ec)) ::chmod(run_dir.c_str(), 0755);
  const auto refuse = [&](const std::string& what, const std::string& why) {
    throw Error(ErrorCode::kUnavailable,
                fmt::format("run directory: '{}' {}: the run would write its files through "
                            "what someone else put there; remove it, or give the run a "
                            "directory only you can write (run.out_dir, run.run_id)",
                            what, why));
  };
  struct stat st {};
  if (::lstat(run_dir.c_str(), &st) != 0) {
    throw Error(ErrorCode::kIo, fmt::format("cannot make the run directory '{}': {}", run_dir,
                                            ec ? ec.message() : std::strerror(errno)));
  }
  if (S_ISLNK(st.st_mode)) refuse(run_dir, "is a symbolic link");
  if (!S_ISDIR(st.st_mode)) refuse(run_dir, "is not a directory");
  if (st.st_uid != ::geteuid()) {
    refuse(run_dir,
           fmt::format("belongs to uid {}, not to this user ({})", st.st_uid, ::geteuid()));
  }
  if ((st.st_mode & 022) != 0) {
    refuse(run_dir, fmt::format("can be written by other users (mode {:o})", st.st_mode & 0777));
  }
  for (const auto& entry : std::filesystem::directory_iterator(run_dir, ec)) {
    struct stat fst {};
    const std::string f = entry.path().string();
    if (::lstat(f.c_str(), &fst) != 0) continue;
    if (S_ISLNK(fst.st_mode)) refuse(f, "is a symbolic link");
    if (fst.st_uid != ::geteuid()) refuse(f, fmt::format("belongs to uid {}", fst.st_uid));
  }
}

RunLock::RunLock(const std::string& run_dir, const char* name) {
  PrepareRunDir(run_dir);
  const std::string path = run_dir + "/" + name;
  fd_ = ::open(path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC | O_NOFOLLOW, 0600);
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
                fmt::format("run directory '{}' is in use by another skysep {} ({}): two "
                            "of them on one run would interleave its files; stop that one first "
                            "(a resume goes on from its checkpoint), or give another run.run_id",
                            run_dir, std::string(name) == kRunLockFile ? "trainer" : "replay",
                            who.empty() ? "its pid is not recorded" : who));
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
