#include "learner/gloo_group.h"

#include <unistd.h>

#include <thread>

#include <fmt/format.h>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/Store.hpp>

#include "common/error.h"
#include "common/log.h"

namespace skysep::learner {
using Clock = std::chrono::steady_clock;

struct GlooGroup::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> group;
};

namespace {

std::string ClaimKey(int rank) { return fmt::format("skysep/rank/{}/claims", rank); }
std::string WhoKey(int rank) { return fmt::format("skysep/rank/{}/who", rank); }

std::string String(const std::vector<uint8_t>& v) { return {v.begin(), v.end()}; }

std::string ThisProcess() {
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  return fmt::format("pid {} on {}", getpid(), host);
}

Error ClaimedTwice(const GlooOptions& o, int rank, int64_t claims) {
  return Error(ErrorCode::kInvalidArgument,
               fmt::format("learner rank {}/{}: rank {} was claimed {} times; refusing to train "
                           "with this group",
                           o.rank, o.size, rank, claims));
}

}  // namespace

GlooGroup::GlooGroup(const GlooOptions& options, c10::intrusive_ptr<c10d::Store> store)
    : options_(options), impl_(new Impl) {
  impl_->store = std::move(store);
  auto logger = log::Get("learner");
  if (options.size < 1 || options.rank < 0 || options.rank >= options.size) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("learner rank {} is outside [0, {})", options.rank, options.size));
  }
  const std::string bind = options.bind_address.empty() ? "interface " + options.bind_interface
                                                        : "address " + options.bind_address;
  logger->info(
      "learner rank {}/{}: meeting the others over the run's bus (Gloo bound to {}), "
      "waiting up to {} s",
      options.rank, options.size, bind, options.timeout.count() / 1000);
  const std::string me = ThisProcess();
  int64_t claims = 0;
  std::string first;
  try {
    claims = impl_->store->add(ClaimKey(options.rank), 1);
    if (claims == 1) {
      impl_->store->set(WhoKey(options.rank), std::vector<uint8_t>(me.begin(), me.end()));
    } else {
      first = String(impl_->store->get(WhoKey(options.rank)));
    }
  } catch (const std::exception& e) {
    throw Error(ErrorCode::kUnavailable,
                fmt::format("learner rank {}/{} could not reach the learner group's store: {}",
                            options.rank, options.size, e.what()));
  }
  if (claims != 1) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("learner rank {}/{}: another process already joined this run as rank "
                            "{} ({}); each learner process needs its own --rank",
                            options.rank, options.size, options.rank, first));
  }
  try {
    auto go = c10d::ProcessGroupGloo::Options::create(options.timeout);
    go->devices.push_back(
        options.bind_address.empty()
            ? c10d::ProcessGroupGloo::createDeviceForInterface(options.bind_interface)
            : c10d::ProcessGroupGloo::createDeviceForHostname(options.bind_address));
    go->threads = 1;
    impl_->group =
        c10::make_intrusive<c10d::ProcessGroupGloo>(impl_->store, options.rank, options.size, go);
  } catch (const std::exception& e) {
    // A rank claimed twice makes the group fail one way or another (its second claimant leaves
    // mid-connection, or the first does once it sees the claims): name that cause when it is.
    for (int r = 0; r < options.size; ++r) {
      int64_t n = 0;
      try {
        n = impl_->store->add(ClaimKey(r), 0);
      } catch (const std::exception&) {
        break;
      }
      if (n > 1) throw ClaimedTwice(options, r, n);
    }
    throw Error(ErrorCode::kUnavailable,
                fmt::format("learner rank {}/{} could not join the learner group (Gloo on {}): "
                            "{}; every rank needs the same run, DDS domain and "
                            "learner.num_learners, and rank 0 must be running",
                            options.rank, options.size, bind, e.what()));
  }
  // Before the first collective: every rank was claimed once, by whom.
  std::string members;
  for (int r = 0; r < options.size; ++r) {
    int64_t n = 0;
    std::string who;
    try {
      n = impl_->store->add(ClaimKey(r), 0);
      if (n == 1) who = String(impl_->store->get(WhoKey(r)));
    } catch (const std::exception& e) {
      throw Error(ErrorCode::kUnavailable,
                  fmt::format("learner rank {}/{}: checking rank {} in the store failed: {}",
                              options.rank, options.size, r, e.what()));
    }
    if (n != 1) throw ClaimedTwice(options, r, n);
    members += fmt::format("{}rank {}: {}", r == 0 ? "" : ", ", r, who);
  }
  logger->info("learner rank {}/{}: the group is complete ({})", options.rank, options.size,
               members);
}

GlooGroup::~GlooGroup() = default;

void GlooGroup::AllReduceSum(torch::Tensor& t) {
  Run("an all-reduce", t,
      [&](std::vector<torch::Tensor>& v) { return impl_->group->allreduce(v); });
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
    impl_->store->setTimeout(wait);  // a store that does not answer within it is rank 0's end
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
    // The store is rank 0's: when it does not answer, rank 0 is gone.
    if (options_.rank != 0) missing = {0};
  }
  return missing;
}

}  // namespace skysep::learner
