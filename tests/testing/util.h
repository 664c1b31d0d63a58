// Helpers shared by the tests that run the skysep binary or read what it wrote. Header-only.
#pragma once

#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace skysep::testing {

// Binds UDP ports [first, first + count) on every address, as a local user blocking a DDS
// domain would, and returns the sockets (close them to free the ports). A port already taken
// (a domain's ports lie in Linux's ephemeral range) is as blocked and is skipped.
inline std::vector<int> BindUdpPorts(int first, int count) {
  std::vector<int> fds;
  for (int port = first; port < first + count; ++port) {
    const int fd = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_ANY);
    a.sin_port = htons(static_cast<uint16_t>(port));
    if (bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) {
      fds.push_back(fd);
    } else {
      close(fd);
    }
  }
  return fds;
}

struct CommandResult {
  int exit_code = -1;  // -1 when the command did not exit normally (killed by a signal)
  std::string output;  // stdout and stderr together
};

// Runs `command` (one simple command) through the shell and waits for it. With `timeout_s`,
// a command still running then gets SIGINT (its whole process group, so a run stops as on
// Ctrl-C and says where it was) and SIGKILL 20 s later; it then exits with 124. A single
// process should pass `whole_group = false`: timeout signals both the group and the process,
// and a second SIGINT that lands after the first was handled means "stop at once".
inline CommandResult RunCommand(const std::string& command, int timeout_s = 0,
                                bool whole_group = true) {
  CommandResult r;
  const std::string limited = timeout_s > 0
                                  ? std::string("timeout ") + (whole_group ? "" : "--foreground ") +
                                        "-s INT -k 20 " + std::to_string(timeout_s) + " " + command
                                  : command;
  FILE* pipe = popen((limited + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// The whole file; empty when it cannot be read.
inline std::string ReadFile(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline int CountLines(const std::filesystem::path& p) {
  std::ifstream in(p);
  int n = 0;
  std::string line;
  while (std::getline(in, line)) ++n;
  return n;
}

// The pid of a process whose command line (arguments joined by spaces) starts with `prefix`
// and contains `part`; 0 while there is none.
inline pid_t FindProcess(const std::string& prefix, const std::string& part = "") {
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmdline = ReadFile(e.path() / "cmdline");
    for (char& c : cmdline) c = c == '\0' ? ' ' : c;
    if (cmdline.rfind(prefix, 0) == 0 && cmdline.find(part) != std::string::npos) {
      return static_cast<pid_t>(std::stol(name));
    }
  }
  return 0;
}

// Waits up to `seconds` for `pred`.
template <class Pred>
bool WaitFor(Pred pred, int seconds) {
  for (int k = 0; k < seconds * 10; ++k) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return pred();
}

}  // namespace skysep::testing
