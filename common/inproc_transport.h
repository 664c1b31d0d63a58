// The in-memory implementation of the transport seam, for the single-process trainer: one
// queue per topic, single-threaded. A message is delivered as published (no copy to bytes, no
// checks: publisher and subscriber are the same program), in publication order; every taker
// sees every message (each Subscriber keeps its own position). A topic can run a callback on
// each publish, so that a single-threaded composition answers a request within the call that
// sends it. Not thread-safe.
#pragma once

#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/transport.h"

namespace skysep::inproc {

template <class M>
class Topic {
 public:
  class Writer : public Publisher<M> {
   public:
    Writer(Topic* topic, std::string sender) : topic_(topic), sender_(std::move(sender)) {}
    void Publish(const M& m) override {
      Received<M> r;
      r.sender = sender_;
      r.seq = ++seq_;
      r.message = m;
      topic_->Deliver(std::move(r));
    }

   private:
    Topic* topic_;
    std::string sender_;
    uint64_t seq_ = 0;
  };

  class Reader : public Subscriber<M> {
   public:
    explicit Reader(Topic* topic) : topic_(topic) {}
    // Never waits: a single-threaded program has nothing to wait for.
    std::vector<Received<M>> Take(std::chrono::milliseconds) override {
      std::vector<Received<M>> out;
      out.swap(inbox_);
      for (const auto& r : out) {
        SenderStats& s = senders_[r.sender];
        ++s.messages;
        s.last_seq = r.seq;
      }
      stats_.accepted += static_cast<int64_t>(out.size());
      return out;
    }
    ReceiveStats stats() const override { return stats_; }
    std::map<std::string, SenderStats, std::less<>> senders() const override { return senders_; }

   private:
    friend class Topic;
    Topic* topic_;
    std::vector<Received<M>> inbox_;
    ReceiveStats stats_;
    std::map<std::string, SenderStats, std::less<>> senders_;
  };

  std::unique_ptr<Writer> MakeWriter(std::string sender) {
    return std::make_unique<Writer>(this, std::move(sender));
  }
  // Receives what is published from now on.
  std::unique_ptr<Reader> MakeReader() {
    auto r = std::make_unique<Reader>(this);
    readers_.push_back(r.get());
    return r;
  }
  // Runs after each publish, once the message is in every reader's queue.
  void OnPublish(std::function<void()> f) { on_publish_ = std::move(f); }

 private:
  void Deliver(Received<M> r) {
    for (size_t k = 0; k < readers_.size(); ++k) {
      if (k + 1 == readers_.size()) {
        readers_[k]->inbox_.push_back(std::move(r));
      } else {
        readers_[k]->inbox_.push_back(r);
      }
    }
    if (on_publish_) on_publish_();
  }

  std::vector<Reader*> readers_;  // outlive the topic's use (owned by the composition)
  std::function<void()> on_publish_;
};

}  // namespace skysep::inproc
