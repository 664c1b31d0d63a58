// Scripts built into the program (plots, credentials), run with an interpreter on this machine.
#pragma once

#include <string>
#include <vector>

namespace skysep {

struct ScriptResult {
  int status = -1;     // waitpid's status: 0 when the script succeeded
  std::string output;  // stdout and stderr together
};

// Writes `text` to `path`, runs `interpreter path args...` (no shell: each argument is passed as
// it is, whatever characters it holds), removes the file and returns the outcome. Throws
// Error(kIo) when the file cannot be written and Error(kUnavailable) when the interpreter
// cannot be started.
ScriptResult RunScript(const std::string& interpreter, const char* text, const std::string& path,
                       const std::vector<std::string>& args);

}  // namespace skysep
