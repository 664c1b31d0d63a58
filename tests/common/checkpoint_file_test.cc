#include "common/checkpoint_file.h"

#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/error.h"
#include "tests/testing/errors.h"
#include "tests/testing/util.h"

namespace skysep {
namespace {

namespace fs = std::filesystem;

// Runs `write` under a 1,000-byte file size limit (a write past it fails, as on a full disk).
void WithSmallFileLimit(const std::function<void()>& write) {
  rlimit old_limit{};
  getrlimit(RLIMIT_FSIZE, &old_limit);
  signal(SIGXFSZ, SIG_IGN);
  rlimit small = old_limit;
  small.rlim_cur = 1000;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  write();
  setrlimit(RLIMIT_FSIZE, &old_limit);
  signal(SIGXFSZ, SIG_DFL);
}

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
  std::string error;
  WithSmallFileLimit([&] {
    try {
      WriteFileAtomic(p.string(), std::string(5000, 'x'));
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kIo);
      error = e.what();
    }
  });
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

TEST(WriteSectionsAtomicTest, WritesWhatPackSectionsWouldAndViewsReadItBack) {
  const fs::path p = fs::path(::testing::TempDir()) / "sections.bin";
  const std::string big(100000, 'b'), tail = "tail";
  // Given out of name order and in pieces; an empty section and an empty piece are kept.
  WriteSectionsAtomic(
      p.string(), "SKYSEPTS", 3,
      {{"zeta",
        {std::string_view(big).substr(0, 40000), "", std::string_view(big).substr(40000), tail}},
       {"alpha", {"one"}},
       {"empty", {}}});
  const Sections want = {{"alpha", "one"}, {"empty", ""}, {"zeta", big + tail}};
  EXPECT_EQ(testing::ReadFile(p), PackSections("SKYSEPTS", 3, want));
  const MappedFile mapped(p.string());
  const SectionViews views = ViewSections(mapped.bytes(), "SKYSEPTS", 3, p.string());
  ASSERT_EQ(views.size(), 3u);
  EXPECT_EQ(views.at("zeta"), big + tail);
  EXPECT_EQ(views.at("empty"), "");
  EXPECT_EQ(UnpackSections(testing::ReadFile(p), "SKYSEPTS", 3, p.string()), want);
  EXPECT_FALSE(fs::exists(p.string() + ".tmp"));
  try {
    WriteSectionsAtomic(p.string(), "SKYSEPTS", 3, {{"a", {"1"}}, {"a", {"2"}}});
    FAIL() << "a section named twice was written";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("'a' given twice"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ViewSections(MappedFile(p.string()).bytes(), "SKYSEPTS", 3, "x").size(), 3u)
      << "a refused write leaves the file as it was";
  fs::remove(p);
}

TEST(WriteSectionsAtomicTest, AFailedWriteKeepsTheOldFileAndRemovesTheTemporary) {
  const fs::path p = fs::path(::testing::TempDir()) / "sections_fail.bin";
  WriteFileAtomic(p.string(), "old");
  const std::string big(5000, 'x');
  WithSmallFileLimit([&] {
    EXPECT_THROW(WriteSectionsAtomic(p.string(), "SKYSEPTS", 1, {{"big", {big}}}), Error);
  });
  EXPECT_EQ(testing::ReadFile(p), "old");
  EXPECT_FALSE(fs::exists(p.string() + ".tmp"));
  fs::remove(p);
}

// A file a user names that is a device or a FIFO is refused before a byte is read (/dev/zero
// would fill memory, a FIFO block forever); a small file's bound is enforced.
TEST(ReadFileTest, DevicesAndFifosAreRefusedAndBoundsHold) {
  for (const auto& read : std::vector<std::function<void()>>{
           [] { (void)ReadFile("/dev/zero"); },
           [] { (void)ReadBoundedFile("/dev/zero", "--config = '/dev/zero'", 1 << 20); }}) {
    const std::string what = testing::ErrorOf(read, ErrorCode::kInvalidArgument);
    EXPECT_NE(what.find("not a regular file"), std::string::npos) << what;
  }
  const std::string f = ::testing::TempDir() + "/bounded_" + std::to_string(::getpid());
  WriteFileAtomic(f, std::string(100, 'x'));
  EXPECT_EQ(ReadBoundedFile(f, "f", 100), std::string(100, 'x'));
  EXPECT_NE(
      testing::ErrorOf([&] { (void)ReadBoundedFile(f, "f", 99); }, ErrorCode::kInvalidArgument)
          .find("100 bytes, over the limit of 99"),
      std::string::npos);
  std::remove(f.c_str());
  testing::ErrorOf([&] { (void)ReadBoundedFile(f, "f", 99); }, ErrorCode::kNotFound);
}

TEST(MappedFileTest, AMissingFileIsNotFoundAndAnEmptyOneIsEmpty) {
  const fs::path p = fs::path(::testing::TempDir()) / "mapped_empty.bin";
  try {
    MappedFile missing(p.string() + ".none");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kNotFound);
    EXPECT_NE(std::string(e.what()).find("mapped_empty.bin.none"), std::string::npos);
  }
  WriteFileAtomic(p.string(), "");
  EXPECT_TRUE(MappedFile(p.string()).bytes().empty());
  EXPECT_THROW(ViewSections(MappedFile(p.string()).bytes(), "SKYSEPTS", 1, p.string()), Error);
  fs::remove(p);
}

}  // namespace
}  // namespace skysep
