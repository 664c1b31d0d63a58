// Cyclone DDS adapter: domains pinned to loopback unless a config file says otherwise, QoS per
// topic kind in one place, and the envelope (proto/envelope.idl) around protobuf payloads.
// DDS return codes become skysep::Error(kUnavailable) here. Nothing else includes dds/dds.h.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

struct dds_sample_info;  // Cyclone's, complete in dds.cc

namespace google::protobuf {
class MessageLite;
}

namespace skysep::dds {

// The built-in configuration: deploy/dds/loopback.xml, compiled in.
const std::string& LoopbackConfigXml();

// Cyclone's default port mapping (DDSI's PB and DG) and the built-in configuration's
// Discovery/MaxAutoParticipantIndex: a participant of domain d with index i receives on UDP
// 7400 + 250 d + 10 + 2 i and the port after it.
inline constexpr int kPortBase = 7400;
inline constexpr int kDomainGain = 250;
inline constexpr int kLoopbackMaxParticipantIndex = 64;

// Empty, or which of domain `domain_id`'s participant ports other processes hold, from index 0
// up to the first free one: the reason Cyclone gives only as "no free participant index".
std::string DomainPortsTaken(int domain_id, int max_participant_index);
// A domain this process has claimed on this machine: an flock on /tmp/skysep-domain-<id>.lock,
// held until the claim is destroyed, so that runs started at the same moment (before either's
// processes bind its ports) never take the same one.
class DomainClaim {
 public:
  DomainClaim(int domain_id, int fd) : domain_id_(domain_id), fd_(fd) {}
  DomainClaim(DomainClaim&& o) noexcept : domain_id_(o.domain_id_), fd_(o.fd_) { o.fd_ = -1; }
  DomainClaim& operator=(DomainClaim&&) = delete;
  ~DomainClaim();
  int domain_id() const { return domain_id_; }

 private:
  int domain_id_;
  int fd_;  // -1: not claimed (every domain was taken)
};

// The first domain from `start` on, wrapping within [lo, hi], that no other skysep process has
// claimed and whose first participant's ports no process holds (DomainPortsTaken(d, 0)
// empty), claimed; `start`, unclaimed, when every one is taken.
DomainClaim FirstFreeDomain(int start, int lo, int hi);

// Kinds of topic; each maps to one QoS (see TopicQosDescription).
enum class TopicKind {
  kData,    // reliable, keep-all, volatile: never silently dropped. Readers must take promptly:
            // a reader that stops taking would stall delivery to every reader of the process,
            // so back-pressure goes through explicit messages (the replay's InsertPermit).
  kLatest,  // reliable, transient-local, keep-last 1: a late reader gets the newest at once
  kStatus,  // best-effort, keep-last 16, volatile: cheap periodic status
};
const char* TopicQosDescription(TopicKind kind);

// The largest sample (envelope and payload) a domain of this process sends or accepts unless
// told otherwise: Cyclone discards larger ones on arrival, before reassembling them.
inline constexpr size_t kDefaultMaxSampleBytes = size_t{16} << 20;

// DDS Security credentials of one participant: a directory made by
// deploy/security/make-credentials.sh (ca.pem, governance.p7s, permissions.p7s and
// <role>.pem / <role>.key) and the role whose identity this participant takes.
struct Credentials {
  std::string dir;
  std::string role;  // learner, replay, actor or monitor
};

// One DDS domain and a participant in it. `config_file` empty = the loopback configuration;
// otherwise a Cyclone XML file the user chose on purpose. `max_sample_bytes` becomes the
// domain's Internal/MaxSampleSize unless the file sets one (the first participant of a domain
// in the process decides). With `security`, the domain runs Cyclone's DDS Security plugins with
// those credentials (unless the file has its own Security section): only participants of the
// same CA match, each within its role's permissions. Not thread-safe to construct; writers and
// readers made from it may be used from one thread each.
class Participant {
 public:
  Participant(int domain_id, const std::string& config_file,
              size_t max_sample_bytes = kDefaultMaxSampleBytes,
              const std::optional<Credentials>& security = std::nullopt);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  int32_t handle() const { return participant_; }
  int domain_id() const { return domain_id_; }
  size_t max_sample_bytes() const { return max_sample_bytes_; }

 private:
  int domain_id_;
  size_t max_sample_bytes_;
  int32_t participant_ = 0;
};

// Whether DDS Security's access control is in force on `participant`: it refuses a writer on a
// topic that no role's permissions grant. A participant made with credentials checks this at
// construction and throws if not (security that fails open is refused).
bool AccessControlInForce(const Participant& participant);

// A sample as received: the envelope fields and the still-serialised payload.
struct Envelope {
  std::string run_id;
  std::string sender;
  // The reader's id of the writing endpoint: one per DDS writer (its GUID), kept when discovery
  // loses the writer and finds it again; not set by the message's content.
  uint64_t writer = 0;
  uint64_t seq = 0;
  uint32_t schema_version = 0;
  std::string payload;
};

// A sample as loaned by DDS: valid only during the callback it is passed to.
struct EnvelopeView {
  std::string_view run_id;
  std::string_view sender;
  uint64_t writer = 0;
  uint64_t seq = 0;
  uint32_t schema_version = 0;
  std::string_view payload;
};

// Writes envelopes on one topic in the partition `run_id`. Sequence numbers start at 1.
// `envelope_run_id`, when not empty, is written instead of `run_id` (tests of foreign runs).
class EnvelopeWriter {
 public:
  EnvelopeWriter(const Participant& participant, const std::string& topic, TopicKind kind,
                 const std::string& run_id, const std::string& sender,
                 const std::string& envelope_run_id = "");
  ~EnvelopeWriter();
  EnvelopeWriter(const EnvelopeWriter&) = delete;
  EnvelopeWriter& operator=(const EnvelopeWriter&) = delete;

  // Serialises and writes `message`; throws Error(kUnavailable) when DDS refuses and
  // Error(kInvalidArgument) for a payload above the participant's max_sample_bytes (DDS would
  // drop it on the reader's side without a word).
  void Write(const google::protobuf::MessageLite& message, uint32_t schema_version);
  // Writes raw payload bytes (tests send malformed payloads this way).
  void WriteBytes(const std::string& payload, uint32_t schema_version);
  // Waits until at least `n` readers match; false on timeout.
  bool WaitForReaders(int n, std::chrono::milliseconds timeout) const;
  // Waits until every matched reliable reader has acknowledged all samples written so far;
  // false on timeout.
  bool WaitForAcks(std::chrono::milliseconds timeout) const;
  // Skips `n` sequence numbers, as if that many samples had been lost (tests of gap counting;
  // a writer that goes on from another's numbers).
  void AdvanceSequence(uint64_t n) { seq_ += n; }
  uint64_t seq() const { return seq_; }         // of the last sample written (0: none)
  void set_seq(uint64_t last) { seq_ = last; }  // the next sample is numbered last + 1
  // Goes back `n` sequence numbers, as if samples were sent again (tests of duplicates).
  void RewindSequence(uint64_t n) { seq_ -= n; }

 private:
  int32_t publisher_ = 0;
  int32_t writer_ = 0;
  std::string topic_;
  size_t max_payload_bytes_;
  std::string run_id_;
  std::string sender_;
  uint64_t seq_ = 0;
};

// Reads envelopes from one topic in the partition `run_id`.
class EnvelopeReader {
 public:
  EnvelopeReader(const Participant& participant, const std::string& topic, TopicKind kind,
                 const std::string& run_id);
  ~EnvelopeReader();
  EnvelopeReader(const EnvelopeReader&) = delete;
  EnvelopeReader& operator=(const EnvelopeReader&) = delete;

  // Waits up to `timeout` for data, then takes at most `max` samples (possibly none).
  std::vector<Envelope> Take(std::chrono::milliseconds timeout, int max = 256);
  // The same without copying: `fn` sees each sample in DDS's loaned memory. Returns the count.
  int TakeEach(std::chrono::milliseconds timeout,
               const std::function<void(const EnvelopeView&)>& fn, int max = 256);
  // Waits until at least `n` writers match; false on timeout.
  bool WaitForWriters(int n, std::chrono::milliseconds timeout) const;

 private:
  // The stable id of the writer DDS knows by `handle`. A writer whose lease expired and that
  // discovery found again has a new handle but the same GUID, so the same id: its sequence
  // numbers go on, and what it sends again is a duplicate, what was lost a gap.
  uint64_t WriterId(uint64_t handle);

  int32_t subscriber_ = 0;
  int32_t reader_ = 0;
  int32_t waitset_ = 0;
  int32_t readcond_ = 0;
  std::vector<void*> samples_;
  std::vector<dds_sample_info> infos_;                    // complete in dds.cc
  std::map<uint64_t, uint64_t> writer_ids_;               // handle -> id
  std::map<std::array<uint8_t, 16>, uint64_t> guid_ids_;  // GUID -> id
};

}  // namespace skysep::dds
