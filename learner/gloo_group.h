// The Collective of K learner processes over PyTorch's c10d: ProcessGroupGloo, ranks meeting
// at a TCPStore that rank 0 serves. Gloo's connections are bound to one interface or address
// only (the DDS configuration's: loopback unless a multi-host file names another).
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <string>

#include "learner/collective.h"

namespace c10d {
class Work;
}  // namespace c10d

namespace skysep::learner {

struct GlooOptions {
  int rank = 0;
  int size = 1;
  std::string rendezvous_host = "127.0.0.1";
  int port = 0;
  // Gloo binds to this interface ("lo") or, when `bind_address` is set, to that address.
  std::string bind_interface = "lo";
  std::string bind_address;
  std::chrono::milliseconds timeout{120000};
};

class GlooGroup : public Collective {
 public:
  // Meets the other ranks: waits up to `timeout` for all of them. Throws Error(kUnavailable)
  // naming the address when they do not come (or the port is taken).
  explicit GlooGroup(const GlooOptions& options);
  ~GlooGroup() override;

  int rank() const override { return options_.rank; }
  int size() const override { return options_.size; }
  void AllReduceSum(torch::Tensor& t) override;
  void Broadcast(torch::Tensor& t) override;
  Stats stats() const override { return stats_; }

  // Each surviving rank sets a key in the store (rank 0's); those not set within `wait` are
  // lost. Rank 0 itself is lost when the store is gone.
  std::vector<int> LostRanks(std::chrono::milliseconds wait) override;

 private:
  struct Impl;
  using Operation =
      std::function<c10::intrusive_ptr<c10d::Work>(std::vector<torch::Tensor>&)>;
  // Runs one collective with the timeout; counts its time and bytes.
  void Run(const char* what, torch::Tensor& t, const Operation& op);
  GlooOptions options_;
  std::unique_ptr<Impl> impl_;
  Stats stats_;
};

// 7400 + 250 * domain + 150 + FNV(run_id) % 100: in the part of the domain's DDS port block
// that Cyclone leaves unused (participant indices < 64), so runs on other domains never meet.
int DerivedRendezvousPort(int domain_id, const std::string& run_id);

}  // namespace skysep::learner
