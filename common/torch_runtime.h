// Process-wide LibTorch settings. Torch-free header.
#pragma once

namespace skysep {

// Sets LibTorch's intra-op thread count (0 = one per core) and returns the count in effect.
int SetTorchThreads(int threads);

}  // namespace skysep
