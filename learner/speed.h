// How fast the learner's update runs on this machine: what `skysep bench` and
// tests/benchmarks/sac_bench measure. Torch-free header; threads are the caller's
// (SetTorchThreads).
#pragma once

#include <memory>

#include "proto/config.pb.h"

namespace skysep::learner {

class Collective;

// GEMM FLOPs of one FNN SAC update at R rows, D inputs, H hidden, counting 2 R in out per Linear
// forward and twice that for a backward pass with weight gradients: target (actor + 2 critic
// forwards), critics (2 x forward + backward), actor loss (actor + 2 critic forwards, actor
// backward, and the critics' input gradients only, their weights being frozen).
double FnnUpdateFlops(double rows, double obs_dim, double hidden);

// GFLOP/s of 2048x256 by 256x256 matrix products in fp32 or bf16, measured for about `seconds`
// after a warm-up.
double MeasureGemmGflops(bool bf16, double seconds);

// The GEMM bound of one FNN update (ms) at `rows` rows and `gflops`.
double GemmBoundMs(double rows, double gflops);

// One SAC update on a fixed batch (2048 scenes of the default paper-profile env, seed 1: 2048
// agent rows or 2048 joint steps x 20 aircraft), with a fresh Sac at default settings.
class UpdateBench {
 public:
  UpdateBench(pb::Architecture architecture, pb::BatchMode mode, bool bf16, int batch_size = 2048);
  ~UpdateBench();
  UpdateBench(const UpdateBench&) = delete;
  UpdateBench& operator=(const UpdateBench&) = delete;

  // One update, untimed (allocator, Adam state).
  void Update();
  // Updates as one rank of data-parallel learners (every rank must call Update alike).
  void set_collective(Collective* collective);
  // Median wall time of at least `iterations` updates, and of as many as fit in `min_seconds`
  // (at most 1,000), after one warm-up; ms.
  double MedianMs(int iterations, double min_seconds = 0);
  int64_t rows() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace skysep::learner
