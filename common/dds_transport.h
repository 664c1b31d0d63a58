// The DDS implementation of the transport seam: protobuf payloads in the envelope, validated on
// arrival. Used only by wiring code.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>

#include "common/dds.h"
#include "common/log.h"
#include "common/transport.h"

namespace skysep::dds {

// The content check of a topic, given the envelope's sender name: "" when acceptable, else the
// reason (common/wire_checks.h has one per message type).
template <class M>
using Validator = std::function<std::string(const M&, std::string_view sender)>;

struct TopicLimits {
  uint32_t schema_version = 1;   // the only version accepted
  size_t max_payload_bytes = kDefaultMaxSampleBytes;
};
// Topics of small messages (requests, reports, control, permits, status): anything above 64 KB
// is refused before it is parsed.
inline constexpr TopicLimits kSmallMessages{1, size_t{64} << 10};

template <class M>
class DdsPublisher : public Publisher<M> {
 public:
  DdsPublisher(const Participant& p, const std::string& topic, TopicKind kind,
               const std::string& run_id, const std::string& sender, uint32_t schema_version = 1)
      : writer_(p, topic, kind, run_id, sender), version_(schema_version) {}
  void Publish(const M& message) override { writer_.Write(message, version_); }
  EnvelopeWriter& writer() { return writer_; }

 private:
  EnvelopeWriter writer_;
  uint32_t version_;
};

// Drops and counts what fails any check; logs the first drop of each reason once. Checks run
// in order: run id, schema version, size, parse, content; only then is the sequence number
// counted, per writer (DDS's writer handle, which a sender cannot forge), so a forged message
// under a real sender's name can neither be taken for a duplicate nor make the real sender's
// messages look like ones. A run id of "*" subscribes to every run on the domain (a wildcard
// partition; monitors).
template <class M>
class DdsSubscriber : public Subscriber<M> {
 public:
  DdsSubscriber(const Participant& p, const std::string& topic, TopicKind kind,
                const std::string& run_id, TopicLimits limits = {}, Validator<M> validator = {})
      : reader_(p, topic, kind, run_id),
        topic_(topic),
        run_id_(run_id),
        limits_(limits),
        validator_(std::move(validator)) {}

  std::vector<Received<M>> Take(std::chrono::milliseconds timeout) override {
    std::vector<Received<M>> out;
    reader_.TakeEach(timeout, [&](const EnvelopeView& e) {
      if (run_id_ != "*" && e.run_id != run_id_) {
        Drop(&stats_.foreign_run, "foreign run id '" + std::string(e.run_id) + "'", e);
        return;
      }
      if (e.schema_version != limits_.schema_version) {
        Drop(&stats_.bad_version, "schema version " + std::to_string(e.schema_version), e);
        return;
      }
      if (e.payload.size() > limits_.max_payload_bytes) {
        Drop(&stats_.oversized, std::to_string(e.payload.size()) + "-byte payload", e);
        return;
      }
      Received<M> r;
      if (!r.message.ParseFromArray(e.payload.data(), static_cast<int>(e.payload.size()))) {
        DropContent(&stats_.malformed, "payload that does not parse", e);
        return;
      }
      if (validator_) {
        const std::string why = validator_(r.message, e.sender);
        if (!why.empty()) {
          DropContent(&stats_.invalid, why, e);
          return;
        }
      }
      if (!CountSequence(e)) {
        Drop(&stats_.duplicates, "sequence number seen before from this writer", e);
        return;
      }
      r.run_id = e.run_id;
      r.sender = e.sender;
      r.writer = e.writer;
      r.seq = e.seq;
      ++stats_.accepted;
      out.push_back(std::move(r));
    });
    return out;
  }

  const ReceiveStats& stats() const { return stats_; }
  // Per sender name: messages accepted, gaps and duplicates.
  const std::map<std::string, SenderStats, std::less<>>& senders() const { return senders_; }
  EnvelopeReader& reader() { return reader_; }

 private:
  // A message of a writer dropped for its content still used its sequence number: the next
  // one is not a gap (the drop is counted as what it was).
  void DropContent(int64_t* counter, const std::string& why, const EnvelopeView& e) {
    const auto [w, fresh] = last_seq_.try_emplace(e.writer, e.seq);
    if (!fresh && e.seq > w->second) w->second = e.seq;
    Drop(counter, why, e);
  }
  void Drop(int64_t* counter, const std::string& why, const EnvelopeView& e) {
    if ((*counter)++ == 0) {
      log::Get("dds")->warn("{}: dropped a message from '{}' (seq {}): {}; further drops of this "
                            "kind are only counted",
                            topic_, e.sender, e.seq, why);
    }
  }
  // Sequence numbers are per writer and start at 1. False for a duplicate (counted by the
  // caller). A writer's first accepted message sets its start: its earlier ones, if any, were
  // dropped above or sent before this reader matched, and are not gaps.
  bool CountSequence(const EnvelopeView& e) {
    auto it = senders_.find(e.sender);
    if (it == senders_.end()) it = senders_.emplace(std::string(e.sender), SenderStats{}).first;
    SenderStats& s = it->second;
    const auto [w, fresh] = last_seq_.try_emplace(e.writer, 0);
    if (!fresh && e.seq <= w->second) {
      ++s.duplicates;
      return false;
    }
    if (!fresh && e.seq > w->second + 1) {
      const auto skipped = static_cast<int64_t>(e.seq - w->second - 1);
      s.gaps += skipped;
      stats_.gaps += skipped;
    }
    w->second = e.seq;
    ++s.messages;
    s.last_seq = e.seq;
    return true;
  }

  EnvelopeReader reader_;
  std::string topic_;
  std::string run_id_;
  TopicLimits limits_;
  Validator<M> validator_;
  ReceiveStats stats_;
  std::map<std::string, SenderStats, std::less<>> senders_;
  std::map<uint64_t, uint64_t> last_seq_;  // per writer handle
};

}  // namespace skysep::dds
