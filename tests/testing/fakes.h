// Fakes of the transport seam (common/transport.h) and the learner's batch source, for unit
// tests of the loops without DDS or subprocesses. Header-only; not thread-safe.
#pragma once

#include <chrono>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/transport.h"
#include "learner/batch_source.h"

namespace skysep::testing {

// Keeps every message it is given.
template <class M>
class RecordingPublisher : public Publisher<M> {
 public:
  void Publish(const M& m) override { messages.push_back(m); }
  bool WaitForReaders(int, std::chrono::milliseconds) override {
    return on_wait ? on_wait() : true;
  }

  std::vector<M> messages;
  std::function<bool()> on_wait;  // what WaitForReaders answers (default: matched)
};

// Hands out what the test pushed, in order, as from the named sender. Reports the sender
// counts the test sets (a real transport computes them).
template <class M>
class QueueSubscriber : public Subscriber<M> {
 public:
  void Push(const M& m, const std::string& sender = "test") {
    Received<M> r;
    r.sender = sender;
    r.seq = ++seq_;
    r.message = m;
    queue_.push_back(std::move(r));
  }
  std::vector<Received<M>> Take(std::chrono::milliseconds) override {
    ++takes;
    if (before_take) before_take(*this);
    std::vector<Received<M>> out(queue_.begin(), queue_.end());
    queue_.clear();
    stats_.accepted += static_cast<int64_t>(out.size());
    return out;
  }
  ReceiveStats stats() const override { return stats_; }
  std::map<std::string, SenderStats, std::less<>> senders() const override { return senders_; }

  ReceiveStats stats_;
  std::map<std::string, SenderStats, std::less<>> senders_;
  int takes = 0;
  std::function<void(QueueSubscriber&)> before_take;  // e.g. a message that comes later

 private:
  std::deque<Received<M>> queue_;
  uint64_t seq_ = 0;
};

// Batches from a function (or none, once it returns nullopt).
class FakeBatchSource : public learner::BatchSource {
 public:
  explicit FakeBatchSource(std::function<std::optional<pb::SampledBatch>()> next)
      : next_(std::move(next)) {}
  std::optional<pb::SampledBatch> Next(std::chrono::milliseconds) override {
    ++calls;
    return next_();
  }
  int calls = 0;

 private:
  std::function<std::optional<pb::SampledBatch>()> next_;
};

}  // namespace skysep::testing
