// The process heap: what skysep's allocator holds, and handing freed pages back.
//
// skysep programs run on jemalloc with page decay off (common/allocator.cc): freed pages stay
// mapped for the next request, which keeps the learner's updates fast, but a long run's
// footprint then only grows: every odd-sized transient (a checkpoint's buffers, a rendered
// figure) leaves pages that later requests do not fit. Services call ReturnFreedPages() after
// such transients (the learner after each checkpoint, the replay after each table snapshot):
// the pages of freed memory go back to the kernel, live memory is untouched, and the next
// requests map what they need again. Without jemalloc (a binary not linked with it) both
// functions do nothing.
#pragma once

#include <cstdint>

namespace skysep::heap {

struct Stats {
  bool available = false;  // jemalloc answered
  int64_t allocated = 0;   // bytes in live allocations
  int64_t resident = 0;    // bytes of the allocator's pages the kernel holds (upper bound)
  int64_t dirty = 0;       // bytes of freed pages still mapped (what ReturnFreedPages frees)
};
Stats Read();

// Purges every arena's freed pages. Returns false when there is no jemalloc to ask.
bool ReturnFreedPages();

}  // namespace skysep::heap
