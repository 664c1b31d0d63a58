#include "common/script.h"

#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>

#include <gtest/gtest.h>

#include "common/error.h"

namespace skysep {
namespace {

namespace fs = std::filesystem;

// Arguments reach the script as they are: quotes, $(...) and ; run nothing (no shell).
TEST(RunScriptTest, ArgumentsAreNeverInterpretedByAShell) {
  const fs::path dir = fs::temp_directory_path() / ("skysep_script_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string pwned = (dir / "PWNED").string();
  const std::vector<std::string> args = {"q'$(touch " + pwned + ")'", "; touch " + pwned, "a b"};
  const ScriptResult r = RunScript("bash", "for a in \"$@\"; do printf '%s|' \"$a\"; done\n",
                                   (dir / "s.sh").string(), args);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output, args[0] + "|" + args[1] + "|" + args[2] + "|");
  EXPECT_FALSE(fs::exists(pwned));
  EXPECT_FALSE(fs::exists(dir / "s.sh")) << "the script file is removed";
  const ScriptResult failed = RunScript("bash", "echo oops; exit 3\n", (dir / "f.sh").string(), {});
  EXPECT_TRUE(WIFEXITED(failed.status) && WEXITSTATUS(failed.status) == 3);
  EXPECT_EQ(failed.output, "oops\n");
  EXPECT_THROW(RunScript("/nonexistent/interpreter", "", (dir / "n.sh").string(), {}), Error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace skysep
