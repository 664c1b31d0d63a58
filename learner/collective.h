// What data-parallel learners need from each other (learner.num_learners > 1). Every rank calls
// the same operations in the same order on tensors of the same shape and dtype (contiguous, on
// the CPU). An operation that fails (a rank gone) or outlasts learner.collective_timeout_s (a
// rank hung) throws Error(kUnavailable); the group is unusable afterwards.
#pragma once

#include <chrono>
#include <cstdint>
#include <vector>

#include <torch/torch.h>

namespace skysep::learner {

class Collective {
 public:
  struct Stats {
    double seconds = 0;  // time spent in collectives, waiting for the slowest rank included
    int64_t bytes = 0;   // payload bytes given to collectives (each rank's own)
    int64_t calls = 0;
  };

  virtual ~Collective() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // Sums `t` over the ranks, in place.
  virtual void AllReduceSum(torch::Tensor& t) = 0;
  // Copies rank 0's `t` into every rank's, in place.
  virtual void Broadcast(torch::Tensor& t) = 0;
  virtual Stats stats() const = 0;
  // After a failed operation: the ranks that did not report within `wait` that they survived
  // it (best effort; empty when unknown).
  virtual std::vector<int> LostRanks(std::chrono::milliseconds wait) = 0;
};

}  // namespace skysep::learner
