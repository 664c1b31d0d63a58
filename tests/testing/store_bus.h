// The learner group's store (learner/bus_store.h) for ranks that are threads of one test: two
// shared topics and the endpoints of each rank's store. The bus must outlive its stores.
#pragma once

#include <chrono>
#include <memory>
#include <mutex>
#include <vector>

#include "learner/bus_store.h"
#include "learner/gloo_group.h"
#include "tests/testing/shared_topic.h"

namespace skysep::testing {

class StoreBus {
 public:
  c10::intrusive_ptr<learner::BusStore> Store(
      int rank, int size, std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    learner::BusStoreTopics t;
    std::lock_guard<std::mutex> lock(mu_);  // ranks are made from several threads
    if (rank == 0) {
      requests_in_.push_back(requests.MakeReader());
      replies_out_.push_back(replies.MakeWriter("learner"));
      t.requests_in = requests_in_.back().get();
      t.replies_out = replies_out_.back().get();
    } else {
      requests_out_.push_back(requests.MakeWriter("learner"));
      replies_in_.push_back(replies.MakeReader());
      t.requests_out = requests_out_.back().get();
      t.replies_in = replies_in_.back().get();
    }
    return c10::make_intrusive<learner::BusStore>(rank, size, t, timeout);
  }
  SharedTopic<pb::StoreRequest> requests;
  SharedTopic<pb::StoreReply> replies;

 private:
  std::mutex mu_;
  std::vector<std::unique_ptr<SharedTopic<pb::StoreRequest>::Reader>> requests_in_;
  std::vector<std::unique_ptr<SharedTopic<pb::StoreRequest>::Writer>> requests_out_;
  std::vector<std::unique_ptr<SharedTopic<pb::StoreReply>::Reader>> replies_in_;
  std::vector<std::unique_ptr<SharedTopic<pb::StoreReply>::Writer>> replies_out_;
};

// Rank `rank` of a two-rank group on loopback.
inline learner::GlooOptions RankOfTwo(int rank, std::chrono::milliseconds timeout) {
  learner::GlooOptions o;
  o.rank = rank;
  o.size = 2;
  o.timeout = timeout;
  return o;
}

}  // namespace skysep::testing
