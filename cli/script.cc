#include "cli/script.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "common/error.h"

namespace skysep::cli {

ScriptResult RunScript(const std::string& interpreter, const char* text, const std::string& path,
                       const std::vector<std::string>& args) {
  {
    std::ofstream s(path, std::ios::trunc);
    s << text;
    if (!s) throw Error(ErrorCode::kIo, "cannot write '" + path + "'");
  }
  std::string cmd = "'" + interpreter + "' '" + path + "'";
  for (const auto& a : args) cmd += " '" + a + "'";
  cmd += " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) {
    std::filesystem::remove(path);
    throw Error(ErrorCode::kUnavailable, "cannot start " + interpreter);
  }
  ScriptResult r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) r.output.append(buf, n);
  r.status = pclose(pipe);
  std::filesystem::remove(path);
  return r;
}

}  // namespace skysep::cli
