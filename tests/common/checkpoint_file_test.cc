#include "common/checkpoint_file.h"

#include <signal.h>
#include <sys/resource.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "common/error.h"
#include "tests/testing/util.h"

namespace skysep {
namespace {

namespace fs = std::filesystem;

TEST(WriteFileAtomicTest, ReplacesTheFileAndLeavesNoTemporary) {
  const fs::path p = fs::path(::testing::TempDir()) / "atomic_ok.bin";
  WriteFileAtomic(p.string(), "first");
  WriteFileAtomic(p.string(), "second");
  EXPECT_EQ(testing::ReadFile(p), "second");
  EXPECT_FALSE(fs::exists(p.string() + ".tmp"));
  fs::remove(p);
}

// A write that fails (here: the file size limit, as a full disk would) removes its temporary,
// keeps the old file and names the file and the reason.
TEST(WriteFileAtomicTest, AFailedWriteKeepsTheOldFileAndRemovesTheTemporary) {
  const fs::path p = fs::path(::testing::TempDir()) / "atomic_fail.bin";
  WriteFileAtomic(p.string(), "old");
  rlimit old_limit{};
  getrlimit(RLIMIT_FSIZE, &old_limit);
  signal(SIGXFSZ, SIG_IGN);
  rlimit small = old_limit;
  small.rlim_cur = 1000;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string error;
  try {
    WriteFileAtomic(p.string(), std::string(5000, 'x'));
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kIo);
    error = e.what();
  }
  setrlimit(RLIMIT_FSIZE, &old_limit);
  signal(SIGXFSZ, SIG_DFL);
  EXPECT_NE(error.find("cannot write '" + p.string() + ".tmp'"), std::string::npos) << error;
  EXPECT_EQ(testing::ReadFile(p), "old");
  EXPECT_FALSE(fs::exists(p.string() + ".tmp"));
  // A rename that fails (the target is a directory) removes the temporary too.
  const fs::path d = fs::path(::testing::TempDir()) / "atomic_dir";
  fs::create_directories(d / "inside");
  EXPECT_THROW(WriteFileAtomic(d.string(), "x"), Error);
  EXPECT_FALSE(fs::exists(d.string() + ".tmp"));
  fs::remove(p);
  fs::remove_all(d);
}

}  // namespace
}  // namespace skysep
