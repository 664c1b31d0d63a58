#include "common/script.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <fstream>

#include "common/error.h"

namespace skysep {

ScriptResult RunScript(const std::string& interpreter, const char* text, const std::string& path,
                       const std::vector<std::string>& args) {
  {
    std::ofstream s(path, std::ios::trunc);
    s << text;
    if (!s) throw Error(ErrorCode::kIo, "cannot write '" + path + "'");
  }
  // No shell: the arguments reach the interpreter as they are, whatever characters they hold.
  std::vector<std::string> all{interpreter, path};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  int out[2];
  if (pipe(out) != 0) {
    std::filesystem::remove(path);
    throw Error(ErrorCode::kUnavailable, "cannot start " + interpreter + ": no pipe");
  }
  const pid_t pid = fork();
  if (pid < 0) {
    close(out[0]);
    close(out[1]);
    std::filesystem::remove(path);
    throw Error(ErrorCode::kUnavailable, "cannot start " + interpreter + ": fork failed");
  }
  if (pid == 0) {
    // The child makes system calls only (a forked child of a threaded process may not allocate).
    dup2(out[1], STDOUT_FILENO);
    dup2(out[1], STDERR_FILENO);
    close(out[0]);
    close(out[1]);
    execvp(argv[0], argv.data());
    static const char kMsg[] = "cannot run the interpreter\n";
    (void)!write(STDERR_FILENO, kMsg, sizeof kMsg - 1);
    _exit(127);
  }
  close(out[1]);
  ScriptResult r;
  char buf[4096];
  for (;;) {
    const ssize_t n = read(out[0], buf, sizeof buf);
    if (n > 0) {
      r.output.append(buf, static_cast<size_t>(n));
    } else if (n == 0 || errno != EINTR) {
      break;
    }
  }
  close(out[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  r.status = status;
  std::filesystem::remove(path);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127 &&
      r.output.find("cannot run the interpreter") != std::string::npos) {
    throw Error(ErrorCode::kUnavailable, "cannot start " + interpreter + " (is it installed?)");
  }
  return r;
}

}  // namespace skysep
