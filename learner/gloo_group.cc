#include "learner/gloo_group.h"

#include <thread>

#include <fmt/format.h>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include "common/checkpoint_file.h"
#include "common/error.h"
#include "common/log.h"

namespace skysep::learner {
using Clock = std::chrono::steady_clock;

struct GlooGroup::Impl {
  c10::intrusive_ptr<c10d::TCPStore> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> group;
};

namespace {

std::string Where(const GlooOptions& o) {
  return fmt::format("{}:{}", o.rendezvous_host, o.port);
}

}  // namespace

int DerivedRendezvousPort(int domain_id, const std::string& run_id) {
  return 7400 + 250 * domain_id + 150 +
         static_cast<int>(Fnv1a64(run_id.data(), run_id.size()) % 100);
}

GlooGroup::GlooGroup(const GlooOptions& options) : options_(options), impl_(new Impl) {
  auto logger = log::Get("learner");
  if (options.size < 1 || options.rank < 0 || options.rank >= options.size) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("learner rank {} is outside [0, {})", options.rank, options.size));
  }
  if (options.port < 1 || options.port > 65535) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("rendezvous port {} is outside [1, 65535]", options.port));
  }
  const std::string bind =
      options.bind_address.empty() ? "interface " + options.bind_interface
                                   : "address " + options.bind_address;
  logger->info("learner rank {}/{}: meeting the others at {} (Gloo bound to {}), waiting up to {} s",
               options.rank, options.size, Where(options), bind, options.timeout.count() / 1000);
  try {
    c10d::TCPStoreOptions so;
    so.port = static_cast<uint16_t>(options.port);
    so.isServer = options.rank == 0;
    so.numWorkers = static_cast<size_t>(options.size);
    so.waitWorkers = false;
    so.timeout = options.timeout;
    impl_->store = c10::make_intrusive<c10d::TCPStore>(options.rendezvous_host, so);
    auto go = c10d::ProcessGroupGloo::Options::create(options.timeout);
    go->devices.push_back(options.bind_address.empty()
                              ? c10d::ProcessGroupGloo::createDeviceForInterface(options.bind_interface)
                              : c10d::ProcessGroupGloo::createDeviceForHostname(options.bind_address));
    go->threads = 1;
    impl_->group = c10::make_intrusive<c10d::ProcessGroupGloo>(impl_->store, options.rank,
                                                              options.size, go);
  } catch (const std::exception& e) {
    throw Error(ErrorCode::kUnavailable,
                fmt::format("learner rank {}/{} could not join the learner group at {} (Gloo on "
                            "{}): {}; every rank needs the same learner.num_learners, "
                            "rendezvous host and port, and rank 0 must be reachable there",
                            options.rank, options.size, Where(options), bind, e.what()));
  }
  logger->info("learner rank {}/{}: the group is complete", options.rank, options.size);
}

GlooGroup::~GlooGroup() = default;

void GlooGroup::AllReduceSum(torch::Tensor& t) {
  Run("an all-reduce", t, [&](std::vector<torch::Tensor>& v) { return impl_->group->allreduce(v); });
}

void GlooGroup::Broadcast(torch::Tensor& t) {
  Run("a broadcast", t, [&](std::vector<torch::Tensor>& v) { return impl_->group->broadcast(v); });
}

void GlooGroup::Run(const char* what, torch::Tensor& t, const Operation& op) {
  const auto t0 = Clock::now();
  try {
    std::vector<torch::Tensor> v{t};
    op(v)->wait(options_.timeout);
  } catch (const std::exception& e) {
    throw Error(ErrorCode::kUnavailable, fmt::format("learner rank {}/{}: {} failed: {}",
                                                     options_.rank, options_.size, what, e.what()));
  }
  stats_.seconds += std::chrono::duration<double>(Clock::now() - t0).count();
  stats_.bytes += t.numel() * static_cast<int64_t>(t.element_size());
  ++stats_.calls;
}

std::vector<int> GlooGroup::LostRanks(std::chrono::milliseconds wait) {
  std::vector<int> missing;
  const auto key = [&](int r) { return fmt::format("skysep/survived/{}", r); };
  try {
    impl_->store->set(key(options_.rank), std::vector<uint8_t>{1});
    const auto deadline = Clock::now() + wait;
    for (int r = 0; r < options_.size; ++r) {
      while (!impl_->store->check({key(r)})) {
        if (Clock::now() >= deadline) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
      if (!impl_->store->check({key(r)})) missing.push_back(r);
    }
  } catch (const std::exception&) {
    // The store is rank 0's: when it is gone, so is rank 0.
    if (options_.rank != 0) missing = {0};
  }
  return missing;
}

}  // namespace skysep::learner
