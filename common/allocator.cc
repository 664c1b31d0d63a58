// Heap settings for every skysep program (linked as an object, so always present).
//
// skysep links jemalloc. The learner allocates and frees tensors of tens of MB on every update
// (40,960 x 256 floats = 42 MB per activation at 2048 joint steps); glibc maps those straight
// from the kernel and unmaps them on free, and re-faulting the pages cost 5.7x the update's time
// (docs/benchmarks.md). jemalloc keeps freed pages for reuse; decay is off, so a process's
// footprint stays at its peak.
extern "C" {
// Read by jemalloc at start-up.
const char* malloc_conf = "dirty_decay_ms:-1,muzzy_decay_ms:-1";
}
