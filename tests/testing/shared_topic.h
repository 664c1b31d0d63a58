// A topic that threads of one test share, as processes share a bus topic: every reader gets
// every message published after it was made; Take waits up to its timeout. `drop` (if set)
// decides per message whether it is lost on the way, as on a lossy network. Thread-safe.
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/transport.h"

namespace skysep::testing {

template <class M>
class SharedTopic {
 public:
  class Writer : public Publisher<M> {
   public:
    Writer(SharedTopic* t, std::string sender) : t_(t), sender_(std::move(sender)) {}
    void Publish(const M& m) override { t_->Deliver(sender_, ++seq_, m); }

   private:
    SharedTopic* t_;
    std::string sender_;
    uint64_t seq_ = 0;  // used by one thread at a time, as a Publisher is
  };

  class Reader : public Subscriber<M> {
   public:
    explicit Reader(SharedTopic* t) : t_(t) {}
    std::vector<Received<M>> Take(std::chrono::milliseconds timeout) override {
      std::unique_lock<std::mutex> lock(t_->mu_);
      t_->cv_.wait_for(lock, timeout, [&] { return !inbox_.empty(); });
      std::vector<Received<M>> out(inbox_.begin(), inbox_.end());
      inbox_.clear();
      stats_.accepted += static_cast<int64_t>(out.size());
      return out;
    }
    ReceiveStats stats() const override {
      std::lock_guard<std::mutex> lock(t_->mu_);
      return stats_;
    }
    std::map<std::string, SenderStats, std::less<>> senders() const override { return {}; }

   private:
    friend class SharedTopic;
    SharedTopic* t_;
    std::deque<Received<M>> inbox_;
    ReceiveStats stats_;
  };

  std::unique_ptr<Writer> MakeWriter(std::string sender) {
    return std::make_unique<Writer>(this, std::move(sender));
  }
  std::unique_ptr<Reader> MakeReader() {
    auto r = std::make_unique<Reader>(this);
    std::lock_guard<std::mutex> lock(mu_);
    readers_.push_back(r.get());
    return r;
  }
  std::function<bool(const M&)> drop;  // set before use
  int64_t dropped() const {
    std::lock_guard<std::mutex> lock(mu_);
    return dropped_;
  }
  int64_t published() const {
    std::lock_guard<std::mutex> lock(mu_);
    return published_;
  }

 private:
  void Deliver(const std::string& sender, uint64_t seq, const M& m) {
    std::lock_guard<std::mutex> lock(mu_);
    ++published_;
    if (drop && drop(m)) {
      ++dropped_;
      return;
    }
    for (Reader* r : readers_) {
      Received<M> got;
      got.sender = sender;
      got.seq = seq;
      got.message = m;
      r->inbox_.push_back(std::move(got));
    }
    cv_.notify_all();
  }

  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::vector<Reader*> readers_;  // outlive the topic's use
  int64_t published_ = 0;
  int64_t dropped_ = 0;
};

}  // namespace skysep::testing
