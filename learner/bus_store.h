// The learner group's c10d Store over the run's bus, in place of c10d's TCPStore: rank 0 holds
// the keys and answers the others' requests (topics skysep/learner_store and its /reply, which
// DDS Security grants the learner identity only), so the rendezvous of the ranks is as
// authenticated as the rest of the run and listens on no socket of its own.
//
// Every operation of a rank other than 0 is a request, resent each second until rank 0 answers
// (rank 0 answers a resent request from its record of the last answer, so an add counts once)
// or the store's timeout passes (then c10::Error, as TCPStore's). Blocking reads (get, wait)
// poll. Rank 0's own operations are local. Thread-safe (Gloo calls it from its threads).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <torch/csrc/distributed/c10d/Store.hpp>

#include "common/transport.h"
#include "proto/wire.pb.h"

namespace skysep::learner {

struct BusStoreTopics {
  Publisher<pb::StoreRequest>* requests_out = nullptr;  // ranks > 0
  Subscriber<pb::StoreReply>* replies_in = nullptr;     // ranks > 0
  Subscriber<pb::StoreRequest>* requests_in = nullptr;  // rank 0
  Publisher<pb::StoreReply>* replies_out = nullptr;     // rank 0
};

class BusStore : public c10d::Store {
 public:
  // Rank 0 starts serving at once; the topics must outlive the store.
  BusStore(int rank, int size, BusStoreTopics topics, std::chrono::milliseconds timeout);
  ~BusStore() override;

  void set(const std::string& key, const std::vector<uint8_t>& value) override;
  std::vector<uint8_t> compareSet(const std::string& key, const std::vector<uint8_t>& expected,
                                  const std::vector<uint8_t>& desired) override;
  std::vector<uint8_t> get(const std::string& key) override;
  int64_t add(const std::string& key, int64_t value) override;
  bool deleteKey(const std::string& key) override;
  bool check(const std::vector<std::string>& keys) override;
  int64_t getNumKeys() override;
  void wait(const std::vector<std::string>& keys) override;
  void wait(const std::vector<std::string>& keys,
            const std::chrono::milliseconds& timeout) override;

  // Requests rank 0 answered so far (a resent one counts once). The topics' subscribers drop
  // and count malformed ones (wire::CheckStoreRequest, CheckStoreReply).
  int64_t served() const;

 private:
  // One operation's answer: `ok` (key found, compare-and-set's outcome), value, number.
  struct Answer {
    bool ok = false;
    std::vector<uint8_t> value;
    int64_t number = 0;
  };
  Answer Apply(const pb::StoreRequest& r);  // on rank 0's keys, under mu_
  Answer Call(pb::StoreRequest r, std::chrono::milliseconds timeout);  // local or remote
  void Serve();                                                        // rank 0's thread

  const int rank_;
  const int size_;
  BusStoreTopics topics_;
  const uint64_t incarnation_;  // tells a restarted rank's requests from its predecessor's
  mutable std::mutex mu_;       // rank 0's keys and counters
  std::condition_variable changed_;
  std::map<std::string, std::vector<uint8_t>> keys_;
  // Rank 0: per rank, the incarnation, id and answer of its last request.
  struct Last {
    uint64_t incarnation = 0;
    uint64_t id = 0;
    pb::StoreReply reply;
  };
  std::map<uint32_t, Last> last_;
  int64_t served_ = 0;
  std::mutex call_mu_;  // ranks > 0: one request in flight
  uint64_t next_id_ = 0;
  bool stopping_ = false;
  std::thread server_;
};

}  // namespace skysep::learner
