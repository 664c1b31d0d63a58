#include "common/heap.h"

#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace skysep::heap {
namespace {

// Resident anonymous memory of this process, bytes (/proc/self/status, RssAnon).
int64_t RssAnon() {
  std::ifstream f("/proc/self/status");
  std::string key;
  int64_t kb = 0;
  while (f >> key) {
    if (key == "RssAnon:") {
      f >> kb;
      return kb * 1024;
    }
    f.ignore(1 << 20, '\n');
  }
  return -1;
}

// With decay off (common/allocator.cc), freed memory stays resident until ReturnFreedPages.
TEST(HeapTest, FreedPagesStayUntilReturnedAndLiveMemoryIsKept) {
  const Stats before = Read();
  ASSERT_TRUE(before.available) << "skysep's tests run on jemalloc (common/allocator.cc)";
  constexpr size_t kBlock = 1 << 20, kBlocks = 96;
  std::vector<char*> blocks;
  for (size_t b = 0; b < kBlocks; ++b) {
    char* p = static_cast<char*>(std::malloc(kBlock));
    std::memset(p, 1 + static_cast<int>(b % 200), kBlock);  // touched: resident
    blocks.push_back(p);
  }
  char* keep = static_cast<char*>(std::malloc(kBlock));
  std::memset(keep, 7, kBlock);
  for (char* p : blocks) std::free(p);
  const Stats freed = Read();
  const int64_t rss_freed = RssAnon();
  EXPECT_GE(freed.dirty, static_cast<int64_t>(kBlocks * kBlock) / 2) << "freed pages are kept";
  ASSERT_TRUE(ReturnFreedPages());
  const Stats returned = Read();
  const int64_t rss_returned = RssAnon();
  EXPECT_LT(returned.dirty, freed.dirty / 8);
  EXPECT_LT(rss_returned, rss_freed - static_cast<int64_t>(kBlocks * kBlock) / 2)
      << "RSS " << rss_freed << " -> " << rss_returned;
  EXPECT_GE(returned.allocated, static_cast<int64_t>(kBlock));
  for (size_t i = 0; i < kBlock; ++i) ASSERT_EQ(keep[i], 7) << "live memory must survive";
  std::free(keep);
}

}  // namespace
}  // namespace skysep::heap
