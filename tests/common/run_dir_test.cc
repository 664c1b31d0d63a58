// A planted run directory (the probe's case): another user pre-creates <out_dir>/<run> with
// links named like the run's files. Nothing is written through them.
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "common/checkpoint_file.h"
#include "common/error.h"
#include "tests/testing/errors.h"
#include "common/run_lock.h"

namespace skysep {
namespace {
namespace fs = std::filesystem;

using testing::ErrorOf;
using testing::Has;

class RunDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = fs::path(::testing::TempDir()) / ("rundir_" + std::to_string(::getpid()));
    fs::remove_all(base_);
    fs::create_directories(base_);
    victim_ = (base_ / "victim.txt").string();
    std::ofstream(victim_) << "precious";
  }
  void TearDown() override { fs::remove_all(base_); }
  std::string Victim() const {
    std::ifstream in(victim_);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  fs::path base_;
  std::string victim_;
};

TEST_F(RunDirTest, ANewRunDirectoryIsThisUsersAloneWhateverTheUmask) {
  const mode_t old = ::umask(0);
  const std::string dir = (base_ / "out" / "run").string();
  PrepareRunDir(dir);
  ::umask(old);
  struct stat st {};
  ASSERT_EQ(::lstat(dir.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0755u);
  PrepareRunDir(dir);  // and again, as a resume finds it
}

TEST_F(RunDirTest, APlantedDirectoryWithLinksIsRefusedBeforeAnythingIsWritten) {
  const fs::path run = base_ / "run";
  fs::create_directories(run);
  for (const char* name : {".run.lock", "episodes.csv", "checkpoint.skyckpt.tmp"}) {
    fs::remove(run / name);
    fs::create_symlink(victim_, run / name);
    const std::string what = ErrorOf([&] { RunLock lock(run.string()); }, ErrorCode::kUnavailable);
    EXPECT_TRUE(Has(what, name) && Has(what, "is a symbolic link")) << what;
    fs::remove(run / name);
  }
  EXPECT_EQ(Victim(), "precious");
  // World-writable, or a link itself.
  fs::permissions(run, fs::perms::all);
  EXPECT_TRUE(Has(ErrorOf([&] { PrepareRunDir(run.string()); }, ErrorCode::kUnavailable),
                  "can be written by other users (mode 777)"));
  fs::permissions(run, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                           fs::perms::others_read | fs::perms::others_exec);
  fs::create_directory_symlink(run, base_ / "alias");
  EXPECT_TRUE(
      Has(ErrorOf([&] { PrepareRunDir((base_ / "alias").string()); }, ErrorCode::kUnavailable),
          "is a symbolic link"));
}

TEST_F(RunDirTest, ADirectoryOfAnotherUserIsRefused) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to give a directory to another user";
  const fs::path run = base_ / "theirs";
  fs::create_directories(run);
  ASSERT_EQ(::chown(run.c_str(), 65534, 65534), 0);
  EXPECT_TRUE(Has(ErrorOf([&] { PrepareRunDir(run.string()); }, ErrorCode::kUnavailable),
                  "belongs to uid 65534"));
  const fs::path mine = base_ / "mine";
  fs::create_directories(mine);
  std::ofstream((mine / "episodes.csv").string()) << "x";
  ASSERT_EQ(::chown((mine / "episodes.csv").c_str(), 65534, 65534), 0);
  EXPECT_TRUE(Has(ErrorOf([&] { PrepareRunDir(mine.string()); }, ErrorCode::kUnavailable),
                  "belongs to uid 65534"));
}

// Writers never follow a link, even one planted after the directory was checked.
TEST_F(RunDirTest, WritersReplaceOrRefuseLinksAndNeverWriteThroughThem) {
  const fs::path run = base_ / "run";
  PrepareRunDir(run.string());
  const std::string ckpt = (run / "checkpoint.skyckpt").string();
  fs::create_symlink(victim_, ckpt + ".tmp");
  WriteFileAtomic(ckpt, "new checkpoint");
  EXPECT_EQ(Victim(), "precious");
  EXPECT_FALSE(fs::is_symlink(ckpt));
  EXPECT_EQ(ReadFile(ckpt), "new checkpoint");
  // A link at the destination is replaced, its target untouched.
  fs::remove(ckpt);
  fs::create_symlink(victim_, ckpt);
  WriteFileAtomic(ckpt, "again");
  EXPECT_FALSE(fs::is_symlink(ckpt));
  EXPECT_EQ(Victim(), "precious");
  // Streams (episodes.csv, events.csv, TensorBoard's file) open only a regular file.
  const std::string csv = (run / "episodes.csv").string();
  fs::create_symlink(victim_, csv);
  EXPECT_TRUE(Has(ErrorOf([&] { CreateRegularFile(csv, true); }, ErrorCode::kUnavailable),
                  "is a symbolic link"));
  EXPECT_EQ(Victim(), "precious");
}

TEST_F(RunDirTest, OneTrainerAndOneReplayPerRun) {
  const std::string run = (base_ / "run").string();
  RunLock trainer(run);
  EXPECT_TRUE(Has(ErrorOf([&] { RunLock again(run); }, ErrorCode::kUnavailable),
                  "in use by another skysep trainer"));
  RunLock replay(run, kReplayLockFile);
  EXPECT_TRUE(Has(ErrorOf([&] { RunLock again(run, kReplayLockFile); }, ErrorCode::kUnavailable),
                  "in use by another skysep replay"));
}

}  // namespace
}  // namespace skysep
