#include "common/torch_runtime.h"

#include <thread>

#include <ATen/Parallel.h>

namespace skysep {

int SetTorchThreads(int threads) {
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  at::set_num_threads(threads);
  return at::get_num_threads();
}

}  // namespace skysep
