// Typed publish/subscribe of protobuf messages: the seam between components and the bus.
// Components take these interfaces; only wiring code creates the DDS implementations
// (common/dds_transport.h), so tests use in-memory fakes.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace skysep {

// A message as received, with its envelope's sender and sequence number.
template <class M>
struct Received {
  std::string run_id;
  std::string sender;
  uint64_t writer = 0;  // the transport's id of the writing endpoint (0 when it has none)
  uint64_t seq = 0;
  M message;
};

// Counts of what a subscriber dropped, by reason, and of sequence gaps.
struct ReceiveStats {
  int64_t accepted = 0;
  int64_t foreign_run = 0;  // envelope run id differs from this run's
  int64_t bad_version = 0;  // schema version not known to this build
  int64_t oversized = 0;    // payload above the topic's size limit
  int64_t malformed = 0;    // payload does not parse
  int64_t invalid = 0;      // parses, but fails the topic's content check
  int64_t gaps = 0;         // sequence numbers skipped (messages lost) across writers
  int64_t duplicates = 0;   // sequence number seen before from the same writer (dropped)
  int64_t dropped() const {
    return foreign_run + bad_version + oversized + malformed + invalid + duplicates;
  }
};

// What one subscriber saw of one sender name (summed over its writers: a restarted process is
// a new writer whose sequence starts again at 1).
struct SenderStats {
  int64_t messages = 0;   // accepted: parsed, valid, not duplicates
  uint64_t last_seq = 0;  // of the sender's latest writer
  int64_t gaps = 0;
  int64_t duplicates = 0;
};

// Sequence numbers of what a subscriber accepted, per writer (a transport's id of the sending
// endpoint, which the sender cannot forge) and summed per sender name. A writer's numbers
// start at 1; its first accepted message sets its start (earlier ones were dropped or sent
// before the subscriber matched, and are not gaps).
class SequenceCounter {
 public:
  // False for a number seen before from `writer` (a duplicate, counted); else counts the
  // numbers skipped since the writer's last as gaps.
  bool Accept(const std::string& sender, uint64_t writer, uint64_t seq) {
    auto it = senders_.find(sender);
    if (it == senders_.end()) it = senders_.emplace(sender, SenderStats{}).first;
    SenderStats& s = it->second;
    const auto [w, fresh] = last_seq_.try_emplace(writer, 0);
    if (!fresh && seq <= w->second) {
      ++s.duplicates;
      return false;
    }
    if (!fresh && seq > w->second + 1) {
      const auto skipped = static_cast<int64_t>(seq - w->second - 1);
      s.gaps += skipped;
      gaps_ += skipped;
    }
    w->second = seq;
    ++s.messages;
    s.last_seq = seq;
    return true;
  }
  // A message dropped for its content still used its number: the next one is no gap.
  void Skip(uint64_t writer, uint64_t seq) {
    const auto [w, fresh] = last_seq_.try_emplace(writer, seq);
    if (!fresh && seq > w->second) w->second = seq;
  }
  const std::map<std::string, SenderStats, std::less<>>& senders() const { return senders_; }
  int64_t gaps() const { return gaps_; }

 private:
  std::map<std::string, SenderStats, std::less<>> senders_;
  std::map<uint64_t, uint64_t> last_seq_;
  int64_t gaps_ = 0;
};

// Publishes messages of type M on one topic. Not thread-safe.
template <class M>
class Publisher {
 public:
  virtual ~Publisher() = default;
  // Throws Error(kUnavailable) when the bus refuses the message.
  virtual void Publish(const M& message) = 0;
  // Waits up to `timeout` until `count` readers are matched (a transport without discovery
  // has them at once).
  virtual bool WaitForReaders(int count, std::chrono::milliseconds timeout) {
    (void)count;
    (void)timeout;
    return true;
  }
  // The sequence number of the last message published (0: none, or a transport without).
  virtual uint64_t last_sequence() const { return 0; }
  // Waits up to `timeout` until every matched reader has acknowledged what was published (a
  // transport without acknowledgements has them at once).
  virtual bool WaitForAcks(std::chrono::milliseconds timeout) {
    (void)timeout;
    return true;
  }
};

// Receives messages of type M from one topic. Not thread-safe.
template <class M>
class Subscriber {
 public:
  virtual ~Subscriber() = default;
  // Waits up to `timeout`, then returns what arrived and passed validation (possibly nothing).
  // Never throws for a bad message: it is dropped and counted.
  virtual std::vector<Received<M>> Take(std::chrono::milliseconds timeout) = 0;
  // What was dropped so far, and per sender name what was accepted (a transport that checks
  // nothing reports what it delivered).
  virtual ReceiveStats stats() const = 0;
  virtual std::map<std::string, SenderStats, std::less<>> senders() const = 0;
};

}  // namespace skysep
