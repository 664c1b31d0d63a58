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
  uint32_t schema_version = 1;  // the only version accepted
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
  bool WaitForReaders(int count, std::chrono::milliseconds timeout) override {
    return writer_.WaitForReaders(count, timeout);
  }
  bool WaitForAcks(std::chrono::milliseconds timeout) override {
    return writer_.WaitForAcks(timeout);
  }
  uint64_t last_sequence() const override { return writer_.seq(); }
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
      if (!sequences_.Accept(std::string(e.sender), e.writer, e.seq)) {
        LogDrop(stats_.duplicates++, "sequence number seen before from this writer", e);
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

  ReceiveStats stats() const override {
    ReceiveStats s = stats_;
    s.gaps = sequences_.gaps();
    return s;
  }
  // Per sender name: messages accepted, gaps and duplicates.
  std::map<std::string, SenderStats, std::less<>> senders() const override {
    return sequences_.senders();
  }
  EnvelopeReader& reader() { return reader_; }

 private:
  // A message of a writer dropped for its content still used its sequence number: the next
  // one is not a gap (the drop is counted as what it was).
  void DropContent(int64_t* counter, const std::string& why, const EnvelopeView& e) {
    sequences_.Skip(e.writer, e.seq);
    Drop(counter, why, e);
  }
  void Drop(int64_t* counter, const std::string& why, const EnvelopeView& e) {
    LogDrop((*counter)++, why, e);
  }
  // Logs the first drop of a kind (`count`: how many came before).
  void LogDrop(int64_t count, const std::string& why, const EnvelopeView& e) {
    if (count == 0) {
      log::Get("dds")->warn(
          "{}: dropped a message from '{}' (seq {}): {}; further drops of this "
          "kind are only counted",
          topic_, e.sender, e.seq, why);
    }
  }
  EnvelopeReader reader_;
  std::string topic_;
  std::string run_id_;
  TopicLimits limits_;
  Validator<M> validator_;
  ReceiveStats stats_;
  SequenceCounter sequences_;
};

}  // namespace skysep::dds
