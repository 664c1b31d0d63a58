// Typed publish/subscribe of protobuf messages: the seam between components and the bus.
// Components take these interfaces; only wiring code creates the DDS implementations
// (common/dds_transport.h), so tests use in-memory fakes.
#pragma once

#include <chrono>
#include <cstdint>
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

// Publishes messages of type M on one topic. Not thread-safe.
template <class M>
class Publisher {
 public:
  virtual ~Publisher() = default;
  // Throws Error(kUnavailable) when the bus refuses the message.
  virtual void Publish(const M& message) = 0;
};

// Receives messages of type M from one topic. Not thread-safe.
template <class M>
class Subscriber {
 public:
  virtual ~Subscriber() = default;
  // Waits up to `timeout`, then returns what arrived and passed validation (possibly nothing).
  // Never throws for a bad message: it is dropped and counted.
  virtual std::vector<Received<M>> Take(std::chrono::milliseconds timeout) = 0;
};

// Counts of what a subscriber dropped, by reason, and of sequence gaps.
struct ReceiveStats {
  int64_t accepted = 0;
  int64_t foreign_run = 0;      // envelope run id differs from this run's
  int64_t bad_version = 0;      // schema version not known to this build
  int64_t oversized = 0;        // payload above the topic's size limit
  int64_t malformed = 0;        // payload does not parse
  int64_t invalid = 0;          // parses, but fails the topic's content check
  int64_t gaps = 0;             // sequence numbers skipped (messages lost) across writers
  int64_t duplicates = 0;       // sequence number seen before from the same writer (dropped)
  int64_t dropped() const {
    return foreign_run + bad_version + oversized + malformed + invalid + duplicates;
  }
};

// What one subscriber saw of one sender name (summed over its writers: a restarted process is
// a new writer whose sequence starts again at 1).
struct SenderStats {
  int64_t messages = 0;  // accepted: parsed, valid, not duplicates
  uint64_t last_seq = 0;  // of the sender's latest writer
  int64_t gaps = 0;
  int64_t duplicates = 0;
};

}  // namespace skysep
