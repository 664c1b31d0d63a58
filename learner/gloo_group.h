// The Collective of K learner processes over PyTorch's c10d: ProcessGroupGloo, ranks meeting
// through a c10d Store (the run's bus: learner/bus_store.h). Gloo's connections are bound to
// one interface or address only (the DDS configuration's: loopback unless a multi-host file
// names another).
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <string>

#include <c10/util/intrusive_ptr.h>

#include "learner/collective.h"

namespace c10d {
class Store;
class Work;
}  // namespace c10d

namespace skysep::learner {

struct GlooOptions {
  int rank = 0;
  int size = 1;
  // Gloo binds to this interface ("lo") or, when `bind_address` is set, to that address.
  std::string bind_interface = "lo";
  std::string bind_address;
  std::chrono::milliseconds timeout{120000};
};

class GlooGroup : public Collective {
 public:
  // Meets the other ranks through `store` (shared with them): claims this rank (a second
  // process claiming it is refused, naming the first), waits up to `timeout` for all of them,
  // then checks that every rank 0..size-1 was claimed exactly once before the first collective.
  // Throws Error(kUnavailable) when they do not come, Error(kInvalidArgument) for a rank taken.
  GlooGroup(const GlooOptions& options, c10::intrusive_ptr<c10d::Store> store);
  ~GlooGroup() override;

  int rank() const override { return options_.rank; }
  int size() const override { return options_.size; }
  void AllReduceSum(torch::Tensor& t) override;
  void Broadcast(torch::Tensor& t) override;
  Stats stats() const override { return stats_; }

  // Each surviving rank sets a key in the store (rank 0's); those not set within `wait` are
  // lost. Rank 0 itself is lost when the store does not answer.
  std::vector<int> LostRanks(std::chrono::milliseconds wait) override;

 private:
  struct Impl;
  using Operation = std::function<c10::intrusive_ptr<c10d::Work>(std::vector<torch::Tensor>&)>;
  // Runs one collective with the timeout; counts its time and bytes.
  void Run(const char* what, torch::Tensor& t, const Operation& op);
  GlooOptions options_;
  std::unique_ptr<Impl> impl_;
  Stats stats_;
};

}  // namespace skysep::learner
