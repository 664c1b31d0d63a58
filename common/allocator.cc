// Heap settings for every skysep program (linked as an object, so always present).
//
// skysep links jemalloc. The learner allocates and frees tensors of tens of MB on every update
// (40,960 x 256 floats = 42 MB per activation at 2048 joint steps); glibc maps those straight
// from the kernel and unmaps them on free, and re-faulting the pages cost 5.7x the update's time
// (docs/benchmarks.md). jemalloc keeps freed pages for reuse; decay is off, so a process's
// footprint stays at its peak.
//
// With decay off, freed neighbouring extents coalesce into ever larger cached ones, and jemalloc
// by default splits a cached extent only for a request at least 1/64 of its size; smaller
// requests map new memory instead. Updates of the relative transformer on batches sampled from
// the replay table hit this: its learner grew ~3 MB per update (24 GB after 6,000 updates) while
// using ~230 MB. lg_extent_max_active_fit:30 lets any cached extent up to 2^30 times the request
// serve it, and the footprint stays flat (tests/learner/learner_memory_test.cc); updates are
// as fast (docs/benchmarks.md, "Learner memory").
extern "C" {
// Read by jemalloc at start-up; MALLOC_CONF in the environment overrides single options.
const char* malloc_conf = "dirty_decay_ms:-1,muzzy_decay_ms:-1,lg_extent_max_active_fit:30";
}
