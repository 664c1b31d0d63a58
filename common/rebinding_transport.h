// Transport objects that outlive the bus objects they forward to. A process that leaves the
// bus and joins it again (a new DDS participant: the actor, when a peer has lost their match
// on its side only) binds them to the new bus's publishers and subscribers; what uses them
// keeps its pointers.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "common/error.h"
#include "common/transport.h"

namespace skysep {

template <class M>
class RebindingSubscriber : public Subscriber<M> {
 public:
  void Bind(Subscriber<M>* inner) { inner_ = inner; }
  std::vector<Received<M>> Take(std::chrono::milliseconds timeout) override {
    return inner_->Take(timeout);
  }
  ReceiveStats stats() const override { return inner_->stats(); }
  std::map<std::string, SenderStats, std::less<>> senders() const override {
    return inner_->senders();
  }

 private:
  Subscriber<M>* inner_ = nullptr;
};

// Publishes on the bound publisher. When that refuses (Error kUnavailable: the bus's write
// timeout), calls `on_refused` with the reason, and tries again on what is bound then, until
// `stopped()`. With `keep`, it keeps what it published, with its sequence number and time,
// until Acknowledge says the reader accepted it; `on_refused` must then bind a new publisher
// and call PublishKept, which sends that again (the refused message last). `keep` is for a
// topic with one reader that says, on a topic of its own, the last number it accepted: the
// bus's own acknowledgements are not enough, since a match that discovery lost and found
// again counts as acknowledged what the lost match swallowed (lease_stopped_test lost step
// messages so, twice).
template <class M>
class RebindingPublisher : public Publisher<M> {
 public:
  RebindingPublisher(bool keep, std::function<void(const std::string&)> on_refused,
                     std::function<bool()> stopped)
      : keep_(keep), on_refused_(std::move(on_refused)), stopped_(std::move(stopped)) {}

  void Bind(Publisher<M>* inner) {
    inner_ = inner;
    ++binds_;
  }

  void Publish(const M& message) override {
    while (true) {
      try {
        inner_->Publish(message);
        if (keep_) Keep(message);
        return;
      } catch (const Error& e) {
        if (e.code() != ErrorCode::kUnavailable || stopped_()) throw;
        if (keep_) Keep(message);
        const uint64_t binds = binds_;
        on_refused_(e.what());
        if (keep_ && binds_ != binds) return;  // PublishKept sent it
        if (keep_) kept_.pop_back();
      }
    }
  }
  // The reader accepted everything numbered up to `through`: that is kept no longer.
  void Acknowledge(uint64_t through) {
    while (!kept_.empty() && kept_.front().seq <= through) kept_.pop_front();
  }
  // Sends again, on the publisher bound now, what the one before had not had acknowledged and
  // numbered after `accepted_through` (the reader's last accepted number), oldest first.
  // Returns how many.
  size_t PublishKept(uint64_t accepted_through) {
    std::deque<Kept> again;
    again.swap(kept_);
    size_t sent = 0;
    for (const Kept& k : again) {
      if (k.seq <= accepted_through) continue;
      Publish(k.message);
      ++sent;
    }
    return sent;
  }
  size_t kept() const { return kept_.size(); }
  // The number of the oldest message kept (0: none).
  uint64_t first_kept_sequence() const { return kept_.empty() ? 0 : kept_.front().seq; }
  // How long the oldest message kept has waited for its acknowledgement (zero: none kept).
  std::chrono::steady_clock::duration unacknowledged_for() const {
    return kept_.empty() ? std::chrono::steady_clock::duration::zero()
                         : std::chrono::steady_clock::now() - kept_.front().sent;
  }
  uint64_t last_sequence() const override { return inner_->last_sequence(); }

  bool WaitForReaders(int count, std::chrono::milliseconds timeout) override {
    return inner_->WaitForReaders(count, timeout);
  }
  bool WaitForAcks(std::chrono::milliseconds timeout) override {
    return inner_->WaitForAcks(timeout);
  }

 private:
  bool keep_;
  std::function<void(const std::string&)> on_refused_;
  std::function<bool()> stopped_;
  Publisher<M>* inner_ = nullptr;
  uint64_t binds_ = 0;
  struct Kept {
    uint64_t seq;
    std::chrono::steady_clock::time_point sent;
    M message;
  };
  void Keep(const M& message) {
    kept_.push_back({inner_->last_sequence(), std::chrono::steady_clock::now(), message});
  }
  std::deque<Kept> kept_;
};

}  // namespace skysep
