#include "common/heap.h"

#include <dlfcn.h>

#include <cstddef>
#include <string>

namespace skysep::heap {
namespace {

using Mallctl = int (*)(const char*, void*, size_t*, void*, size_t);

// jemalloc's mallctl when the process runs on it (looked up, not linked: libraries using this
// also end up in binaries without skysep's allocator object, e.g. a Python extension).
Mallctl Find() {
  static const Mallctl f = reinterpret_cast<Mallctl>(dlsym(RTLD_DEFAULT, "mallctl"));
  return f;
}

template <class T>
bool Get(Mallctl m, const char* name, T* out) {
  size_t size = sizeof(T);
  return m(name, out, &size, nullptr, 0) == 0;
}

}  // namespace

Stats Read() {
  Stats s;
  const Mallctl m = Find();
  if (m == nullptr) return s;
  uint64_t epoch = 1;
  size_t esize = sizeof epoch;
  if (m("epoch", &epoch, &esize, &epoch, esize) != 0) return s;  // refreshes the statistics
  size_t allocated = 0, resident = 0, page = 4096, pdirty = 0;
  if (!Get(m, "stats.allocated", &allocated) || !Get(m, "stats.resident", &resident)) return s;
  Get(m, "arenas.page", &page);
  // MALLCTL_ARENAS_ALL (4096) merges every arena.
  if (Get(m, "stats.arenas.4096.pdirty", &pdirty)) s.dirty = static_cast<int64_t>(pdirty * page);
  s.available = true;
  s.allocated = static_cast<int64_t>(allocated);
  s.resident = static_cast<int64_t>(resident);
  return s;
}

bool ReturnFreedPages() {
  const Mallctl m = Find();
  if (m == nullptr) return false;
  // Flushes this thread's cache first, so its freed blocks are purged too.
  m("thread.tcache.flush", nullptr, nullptr, nullptr, 0);
  return m("arena.4096.purge", nullptr, nullptr, nullptr, 0) == 0;
}

}  // namespace skysep::heap
