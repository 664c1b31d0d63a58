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
// `stopped()`. With `keep`, it keeps what it published, with its sequence number, until every
// matched reader (at least one) has acknowledged it; `on_refused` must then bind a new
// publisher and call PublishKept, which sends that again (the refused message last). `keep` is for a topic with
// one reader, which tells PublishKept the last number it accepted: a match lost on the
// reader's side then swallows nothing, and nothing is sent twice.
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
    // Acknowledged by every matched reader, and there is one: with none matched (discovery lost
    // it), "every reader acknowledged" holds vacuously and says nothing of what it received.
    if (keep_ && inner_->WaitForReaders(1, std::chrono::milliseconds(0)) &&
        inner_->WaitForAcks(std::chrono::milliseconds(0)))
      kept_.clear();
    while (true) {
      try {
        inner_->Publish(message);
        if (keep_) kept_.push_back({inner_->last_sequence(), message});
        return;
      } catch (const Error& e) {
        if (e.code() != ErrorCode::kUnavailable || stopped_()) throw;
        if (keep_) kept_.push_back({inner_->last_sequence(), message});
        const uint64_t binds = binds_;
        on_refused_(e.what());
        if (keep_ && binds_ != binds) return;  // PublishKept sent it
        if (keep_) kept_.pop_back();
      }
    }
  }
  // Sends again, on the publisher bound now, what the one before had not had acknowledged and
  // numbered after `accepted_through` (the reader's last accepted number), oldest first.
  // Returns how many.
  size_t PublishKept(uint64_t accepted_through) {
    std::deque<std::pair<uint64_t, M>> again;
    again.swap(kept_);
    size_t sent = 0;
    for (const auto& [seq, m] : again) {
      if (seq <= accepted_through) continue;
      Publish(m);
      ++sent;
    }
    return sent;
  }
  size_t kept() const { return kept_.size(); }
  // The number of the oldest message kept (0: none).
  uint64_t first_kept_sequence() const { return kept_.empty() ? 0 : kept_.front().first; }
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
  std::deque<std::pair<uint64_t, M>> kept_;
};

}  // namespace skysep
