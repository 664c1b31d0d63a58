#include "common/dds.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include <fcntl.h>
#include <netinet/in.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <unistd.h>

#include <dds/dds.h>
#include <fmt/format.h>
#include <google/protobuf/message_lite.h>

#include "common/dds_loopback_xml.h"
#include "common/dds_xml.h"
#include "common/checkpoint_file.h"
#include "common/error.h"
#include "common/log.h"
#include "envelope.h"

namespace skysep::dds {
namespace {

// Sample buffers up to this size are reused from one take to the next.
constexpr uint32_t kKeepSampleBufferBytes = 1u << 20;

[[noreturn]] void Fail(const std::string& what, dds_return_t rc) {
  throw Error(ErrorCode::kUnavailable, "DDS: " + what + ": " + dds_strretcode(rc));
}

int32_t Checked(int32_t entity, const std::string& what) {
  if (entity < 0) Fail(what, entity);
  return entity;
}

// Whether this process could bind UDP `port` on every address (as Cyclone's receive sockets do).
bool UdpPortFree(int port) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return true;  // no answer: assume free, so no false diagnosis
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_ANY);
  a.sin_port = htons(static_cast<uint16_t>(port));
  const bool ok = bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 || errno != EADDRINUSE;
  close(fd);
  return ok;
}

}  // namespace

std::string DomainPortsTaken(int domain_id, int max_participant_index) {
  const int first = kPortBase + kDomainGain * domain_id + 10;
  int taken = 0;
  for (int i = 0; i <= max_participant_index; ++i) {
    const int port = first + 2 * i;
    if (port + 1 > 65535 || (UdpPortFree(port) && UdpPortFree(port + 1))) break;
    ++taken;
  }
  if (taken == 0) return "";
  return fmt::format(
      "UDP ports {}-{} (participant indices 0-{} of domain {}, Cyclone's default "
      "port mapping) are already bound by other processes (`ss -ulnp` names them)",
      first, first + 2 * taken - 1, taken - 1, domain_id);
}

DomainClaim::~DomainClaim() {
  if (fd_ >= 0) close(fd_);
}

DomainClaim FirstFreeDomain(int start, int lo, int hi) {
  const int n = hi - lo + 1;
  for (int k = 0; k < n; ++k) {
    const int d = lo + (start - lo + k) % n;
    const std::string path = fmt::format("/tmp/skysep-domain-{}.lock", d);
    // Read-only (flock needs no more), so another user's runs can claim a file this one made;
    // one that cannot be opened counts as claimed.
    const int fd = open(path.c_str(), O_RDONLY | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd < 0) continue;
    if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
      close(fd);
      continue;
    }
    if (DomainPortsTaken(d, 0).empty()) return DomainClaim(d, fd);
    close(fd);
  }
  return DomainClaim(start, -1);
}

namespace {

// Fails for a domain or participant Cyclone could not create, naming taken ports as the cause
// when they are (a blocked domain otherwise reads as a bare "Error").
[[noreturn]] void FailDomain(const std::string& what, int domain_id, dds_return_t rc) {
  const std::string taken = DomainPortsTaken(domain_id, kLoopbackMaxParticipantIndex);
  if (taken.empty()) Fail(what, rc);
  throw Error(ErrorCode::kUnavailable,
              fmt::format("DDS: {}: {}: {}; choose another transport.domain_id, or stop what holds "
                          "them",
                          what, dds_strretcode(rc), taken));
}

// The QoS of each topic kind; the one place QoS is chosen.
dds_qos_t* MakeQos(TopicKind kind) {
  dds_qos_t* qos = dds_create_qos();
  switch (kind) {
    case TopicKind::kData:
      // A full reader blocks the writer (that is how a throttled replay holds actors back);
      // after 60 s the write fails and the caller retries.
      dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(60));
      dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
      dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
      break;
    case TopicKind::kLatest:
      dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(10));
      dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
      break;
    case TopicKind::kStatus:
      dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 16);
      dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
      break;
  }
  return qos;
}

int32_t MakeTopic(const Participant& p, const std::string& name, TopicKind kind) {
  dds_qos_t* qos = MakeQos(kind);
  const int32_t topic =
      dds_create_topic(p.handle(), &skysep_wire_Envelope_desc, name.c_str(), qos, nullptr);
  dds_delete_qos(qos);
  return Checked(topic, "create topic '" + name + "'");
}

// Named in no role's permissions (deploy/security/make-credentials.sh grants named topics only).
constexpr const char* kSecurityProbeTopic = "skysep/security_probe";

bool RefusedBySecurity(int32_t entity_or_rc) {
  return entity_or_rc == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY;
}

// True when access control refuses a writer on a topic no permission grants, false when the
// writer is made (security is not in force); throws when the probe itself cannot be made.
bool ProbeAccessControl(int32_t participant) {
  dds_qos_t* qos = MakeQos(TopicKind::kStatus);
  const int32_t topic =
      dds_create_topic(participant, &skysep_wire_Envelope_desc, kSecurityProbeTopic, qos, nullptr);
  int32_t writer = topic;
  if (topic > 0) {
    writer = dds_create_writer(participant, topic, qos, nullptr);
    if (writer > 0) dds_delete(writer);
    dds_delete(topic);
  }
  dds_delete_qos(qos);
  if (topic < 0 && !RefusedBySecurity(topic)) {
    Fail(std::string("create the security probe's topic '") + kSecurityProbeTopic + "'", topic);
  }
  return RefusedBySecurity(writer);
}

dds_qos_t* PartitionQos(const std::string& run_id) {
  dds_qos_t* qos = dds_create_qos();
  dds_qset_partition1(qos, run_id.c_str());
  return qos;
}

bool WaitMatched(int32_t entity, bool publication, int n, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    int count = 0;
    if (publication) {
      dds_publication_matched_status_t st;
      if (dds_get_publication_matched_status(entity, &st) == DDS_RETCODE_OK) {
        count = static_cast<int>(st.current_count);
      }
    } else {
      dds_subscription_matched_status_t st;
      if (dds_get_subscription_matched_status(entity, &st) == DDS_RETCODE_OK) {
        count = static_cast<int>(st.current_count);
      }
    }
    if (count >= n) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

// A DDS configuration is a small regular file: a device (/dev/zero) or a FIFO is refused
// before it is read, so it can neither exhaust memory nor block.
constexpr std::uintmax_t kMaxConfigBytes = 1 << 20;

std::string ReadConfigFile(const std::string& path) {
  return ReadBoundedFile(path, "transport.dds_config_file = '" + path + "'", kMaxConfigBytes);
}

// Domains are process-wide in Cyclone: the first participant on a domain id creates it with
// its configuration, later ones share it, the last one deletes it.
struct DomainEntry {
  int32_t entity = 0;
  int users = 0;
  std::string config_file;
};
std::mutex g_domains_mu;
std::map<int, DomainEntry>& Domains() {
  static auto* domains = new std::map<int, DomainEntry>();
  return *domains;
}

// `xml` with Internal/MaxSampleSize set to `bytes`, unless it sets one itself.
std::string WithMaxSampleSize(std::string xml, size_t bytes) {
  if (xml.find("MaxSampleSize") != std::string::npos) return xml;
  const std::string setting = "<MaxSampleSize>" + std::to_string(bytes) + "B</MaxSampleSize>";
  if (const size_t at = xml.find("</Internal>"); at != std::string::npos) {
    return xml.insert(at, setting);
  }
  if (const size_t at = xml.find("</Domain>"); at != std::string::npos) {
    return xml.insert(at, "<Internal>" + setting + "</Internal>");
  }
  return xml;
}

// Where Debian's libddsc0debian keeps Cyclone's security plugins (not on the library path).
constexpr const char* kSecurityPluginDir = "/usr/lib/x86_64-linux-gnu/libddsc0debian";

// `xml` with a Security section for `cred` in every domain (dds_xml.h says what is refused).
std::string WithSecurity(std::string xml, const Credentials& cred, const std::string& source) {
  const std::string dir = std::filesystem::absolute(cred.dir).string();
  for (const std::string& f : std::vector<std::string>{
           "ca.pem", "governance.p7s", "permissions.p7s", cred.role + ".pem", cred.role + ".key"}) {
    if (!std::filesystem::exists(dir + "/" + f)) {
      throw Error(ErrorCode::kNotFound, "DDS Security: '" + dir + "/" + f + "' does not exist");
    }
  }
  const auto lib = [](const char* name, const char* fn) {
    return fmt::format(
        R"(<Library path="{}/libdds_security_{}.so" initFunction="init_{}" finalizeFunction="finalize_{}"/>)",
        kSecurityPluginDir, name, fn, fn);
  };
  const std::string section = fmt::format(
      "<Security><Authentication>{}<IdentityCA>file:{}/ca.pem</IdentityCA>"
      "<IdentityCertificate>file:{}/{}.pem</IdentityCertificate>"
      "<PrivateKey>file:{}/{}.key</PrivateKey></Authentication>"
      "<AccessControl>{}<PermissionsCA>file:{}/ca.pem</PermissionsCA>"
      "<Governance>file:{}/governance.p7s</Governance>"
      "<Permissions>file:{}/permissions.p7s</Permissions></AccessControl>"
      "<Cryptographic>{}</Cryptographic></Security>",
      lib("auth", "authentication"), dir, dir, cred.role, dir, cred.role,
      lib("ac", "access_control"), dir, dir, dir, lib("crypto", "crypto"));
  return SecureDomainXml(xml, section, source);
}

// Cyclone's own log lines (warnings and errors; tracing stays off; `message` is the text without
// Cyclone's header) go through skysep's log: a kind of line (its words holding digits blanked)
// once, then a count of the repeats at most once a minute: 50 participants of another CA
// printed 2.1 MB a minute of "Remote secure participant ... not allowed" straight to stderr.
struct CycloneLogState {
  std::mutex mu;
  struct Kind {
    int64_t unreported = 0;
    std::chrono::steady_clock::time_point last;
  };
  std::map<std::string, Kind> kinds;
};

std::string KindOf(std::string_view line) {
  // Words that hold a digit (GUIDs, addresses, counts) become '*'.
  std::string k, word;
  const auto flush = [&] {
    k += std::any_of(word.begin(), word.end(),
                     [](char c) { return std::isdigit(static_cast<unsigned char>(c)); })
             ? std::string("*")
             : word;
    word.clear();
  };
  for (char c : line) {
    if (c == ' ') {
      flush();
      k += ' ';
    } else {
      word += c;
    }
  }
  flush();
  return k.substr(0, 200);
}

void CycloneLogSink(void* data, const dds_log_data_t* m) {
  auto* st = static_cast<CycloneLogState*>(data);
  std::string_view text(m->message, m->size);
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.remove_suffix(1);
  if (text.empty()) return;
  if (text.find(kSecurityProbeTopic) != std::string_view::npos) {
    // The refusal the access-control probe expects (ProbeAccessControl): not a fault.
    log::Get("dds")->debug("cyclone: {} (the expected answer to skysep's security probe)", text);
    return;
  }
  const auto now = std::chrono::steady_clock::now();
  int64_t repeats = 0;
  {
    std::lock_guard<std::mutex> lock(st->mu);
    auto [it, fresh] = st->kinds.try_emplace(KindOf(text));
    CycloneLogState::Kind& k = it->second;
    if (!fresh) {
      ++k.unreported;
      if (now - k.last < std::chrono::seconds(60)) return;
      repeats = k.unreported;
    }
    k.unreported = 0;
    k.last = now;
  }
  auto logger = log::Get("dds");
  const std::string line =
      repeats > 0
          ? fmt::format("cyclone: {} (and {} more like it in the last minute)", text, repeats - 1)
          : fmt::format("cyclone: {}", text);
  if (m->priority & (DDS_LC_FATAL | DDS_LC_ERROR)) {
    logger->error("{}", line);
  } else if (m->priority & DDS_LC_WARNING) {
    logger->warn("{}", line);
  } else {
    logger->debug("{}", line);
  }
}

void RouteCycloneLog() {
  static CycloneLogState* state = [] {
    auto* st = new CycloneLogState();  // lives as long as Cyclone may call it
    dds_set_log_sink(&CycloneLogSink, st);
    return st;
  }();
  (void)state;
}

void AcquireDomain(int domain_id, const std::string& config_file, size_t max_sample_bytes,
                   const std::optional<Credentials>& security) {
  RouteCycloneLog();
  std::lock_guard<std::mutex> lock(g_domains_mu);
  DomainEntry& entry = Domains()[domain_id];
  const std::string identity =
      config_file + (security ? "|" + security->dir + "|" + security->role : std::string());
  if (entry.users == 0) {
    std::string xml = WithMaxSampleSize(
        config_file.empty() ? std::string(kLoopbackXml) : ReadConfigFile(config_file),
        max_sample_bytes);
    if (security) {
      try {
        xml =
            WithSecurity(std::move(xml), *security,
                         config_file.empty() ? std::string("the built-in loopback configuration")
                                             : "transport.dds_config_file = '" + config_file + "'");
      } catch (...) {
        Domains().erase(domain_id);
        throw;
      }
    }
    const int32_t d = dds_create_domain(static_cast<dds_domainid_t>(domain_id), xml.c_str());
    if (d < 0) {
      Domains().erase(domain_id);
      FailDomain("create domain " + std::to_string(domain_id) +
                     (config_file.empty() ? " (loopback)" : " with " + config_file),
                 domain_id, d);
    }
    entry.entity = d;
    entry.config_file = identity;
  } else if (entry.config_file != identity) {
    throw Error(ErrorCode::kInvalidArgument,
                "DDS domain " + std::to_string(domain_id) + " is already open in this process " +
                    "with another configuration ('" + entry.config_file + "')");
  }
  ++entry.users;
}

void ReleaseDomain(int domain_id) {
  std::lock_guard<std::mutex> lock(g_domains_mu);
  auto it = Domains().find(domain_id);
  if (it == Domains().end()) return;
  if (--it->second.users == 0) {
    dds_delete(it->second.entity);
    Domains().erase(it);
  }
}

}  // namespace

bool AccessControlInForce(const Participant& participant) {
  return ProbeAccessControl(participant.handle());
}

const std::string& LoopbackConfigXml() {
  static const std::string xml(kLoopbackXml);
  return xml;
}

const char* TopicQosDescription(TopicKind kind) {
  switch (kind) {
    case TopicKind::kData:
      return "reliable, keep-all, volatile";
    case TopicKind::kLatest:
      return "reliable, transient-local, keep-last 1";
    case TopicKind::kStatus:
      return "best-effort, keep-last 16, volatile";
  }
  return "";
}

Participant::Participant(int domain_id, const std::string& config_file, size_t max_sample_bytes,
                         const std::optional<Credentials>& security)
    : domain_id_(domain_id), max_sample_bytes_(max_sample_bytes) {
  auto logger = log::Get("dds");
  if (std::getenv("CYCLONEDDS_URI") != nullptr) {
    logger->warn(
        "CYCLONEDDS_URI is set but not used: skysep applies {} (set "
        "transport.dds_config_file to choose a configuration)",
        config_file.empty() ? "its loopback configuration" : config_file);
  }
  AcquireDomain(domain_id, config_file, max_sample_bytes, security);
  participant_ = dds_create_participant(static_cast<dds_domainid_t>(domain_id), nullptr, nullptr);
  if (participant_ < 0) {
    const dds_return_t rc = participant_;
    ReleaseDomain(domain_id);
    FailDomain("create participant on domain " + std::to_string(domain_id), domain_id, rc);
  }
  if (security && !ProbeAccessControl(participant_)) {
    dds_delete(participant_);
    participant_ = 0;
    ReleaseDomain(domain_id);
    throw Error(ErrorCode::kUnavailable,
                fmt::format("DDS Security is not in force on domain {} (credentials {}, role {}): "
                            "a writer on '{}', which no permission grants, was allowed; refusing "
                            "to run unprotected (check transport.dds_config_file, or set "
                            "transport.security = off to run without security on purpose)",
                            domain_id, security->dir, security->role, kSecurityProbeTopic));
  }
  logger->debug("participant on domain {} ({}{})", domain_id,
                config_file.empty() ? "loopback" : config_file,
                security ? ", DDS Security as " + security->role : std::string());
}

Participant::~Participant() {
  if (participant_ > 0) dds_delete(participant_);
  ReleaseDomain(domain_id_);
}

EnvelopeWriter::EnvelopeWriter(const Participant& participant, const std::string& topic,
                               TopicKind kind, const std::string& run_id, const std::string& sender,
                               const std::string& envelope_run_id)
    : topic_(topic),
      // The envelope's strings and CDR framing around the payload.
      max_payload_bytes_(
          participant.max_sample_bytes() -
          std::min<size_t>(participant.max_sample_bytes(), 1024 + run_id.size() + sender.size())),
      run_id_(envelope_run_id.empty() ? run_id : envelope_run_id),
      sender_(sender) {
  const int32_t t = MakeTopic(participant, topic, kind);
  dds_qos_t* pqos = PartitionQos(run_id);
  publisher_ = dds_create_publisher(participant.handle(), pqos, nullptr);
  dds_delete_qos(pqos);
  Checked(publisher_, "create publisher");
  dds_qos_t* qos = MakeQos(kind);
  writer_ = dds_create_writer(publisher_, t, qos, nullptr);
  dds_delete_qos(qos);
  Checked(writer_, "create writer on '" + topic + "'");
}

EnvelopeWriter::~EnvelopeWriter() {
  if (publisher_ > 0) dds_delete(publisher_);
}

void EnvelopeWriter::Write(const google::protobuf::MessageLite& message, uint32_t schema_version) {
  std::string bytes;
  if (!message.SerializeToString(&bytes)) {
    throw Error(ErrorCode::kInternal, "cannot serialise " + message.GetTypeName());
  }
  WriteBytes(bytes, schema_version);
}

void EnvelopeWriter::WriteBytes(const std::string& payload, uint32_t schema_version) {
  if (payload.size() > max_payload_bytes_) {
    throw Error(ErrorCode::kInvalidArgument, "DDS: a " + std::to_string(payload.size()) +
                                                 "-byte message on '" + topic_ +
                                                 "' is above the transport's sample size limit (" +
                                                 std::to_string(max_payload_bytes_) +
                                                 " bytes of payload); readers would drop it");
  }
  skysep_wire_Envelope sample{};
  sample.run_id = const_cast<char*>(run_id_.c_str());
  sample.sender = const_cast<char*>(sender_.c_str());
  sample.seq = ++seq_;
  sample.schema_version = schema_version;
  sample.payload._length = static_cast<uint32_t>(payload.size());
  sample.payload._maximum = sample.payload._length;
  sample.payload._buffer = reinterpret_cast<uint8_t*>(const_cast<char*>(payload.data()));
  sample.payload._release = false;
  const dds_return_t rc = dds_write(writer_, &sample);
  if (rc != DDS_RETCODE_OK) Fail("write", rc);
}

bool EnvelopeWriter::WaitForReaders(int n, std::chrono::milliseconds timeout) const {
  return WaitMatched(writer_, true, n, timeout);
}

bool EnvelopeWriter::WaitForAcks(std::chrono::milliseconds timeout) const {
  return dds_wait_for_acks(writer_, DDS_MSECS(timeout.count())) == DDS_RETCODE_OK;
}

EnvelopeReader::EnvelopeReader(const Participant& participant, const std::string& topic,
                               TopicKind kind, const std::string& run_id) {
  const int32_t t = MakeTopic(participant, topic, kind);
  dds_qos_t* sqos = PartitionQos(run_id);
  subscriber_ = dds_create_subscriber(participant.handle(), sqos, nullptr);
  dds_delete_qos(sqos);
  Checked(subscriber_, "create subscriber");
  dds_qos_t* qos = MakeQos(kind);
  reader_ = dds_create_reader(subscriber_, t, qos, nullptr);
  dds_delete_qos(qos);
  Checked(reader_, "create reader on '" + topic + "'");
  waitset_ = Checked(dds_create_waitset(participant.handle()), "create waitset");
  readcond_ = Checked(dds_create_readcondition(reader_, DDS_ANY_STATE), "create readcondition");
  Checked(dds_waitset_attach(waitset_, readcond_, reader_), "attach readcondition");
}

EnvelopeReader::~EnvelopeReader() {
  if (waitset_ > 0) dds_delete(waitset_);
  if (subscriber_ > 0) dds_delete(subscriber_);
  for (void* s : samples_) dds_sample_free(s, &skysep_wire_Envelope_desc, DDS_FREE_ALL);
}

std::vector<Envelope> EnvelopeReader::Take(std::chrono::milliseconds timeout, int max) {
  std::vector<Envelope> out;
  TakeEach(
      timeout,
      [&](const EnvelopeView& v) {
        out.push_back({std::string(v.run_id), std::string(v.sender), v.writer, v.seq,
                       v.schema_version, std::string(v.payload)});
      },
      max);
  return out;
}

int EnvelopeReader::TakeEach(std::chrono::milliseconds timeout,
                             const std::function<void(const EnvelopeView&)>& fn, int max) {
  dds_waitset_wait(waitset_, nullptr, 0, DDS_MSECS(timeout.count()));
  // Samples owned by this reader and reused: DDS deserialises into their buffers, growing them
  // as needed, instead of allocating a loan per call.
  while (samples_.size() < static_cast<size_t>(max)) {
    samples_.push_back(dds_alloc(sizeof(skysep_wire_Envelope)));
  }
  infos_.resize(samples_.size());
  const dds_return_t n = dds_take(reader_, samples_.data(), infos_.data(), static_cast<size_t>(max),
                                  static_cast<uint32_t>(max));
  if (n < 0) Fail("take", n);
  int count = 0;
  for (int i = 0; i < n; ++i) {
    if (!infos_[static_cast<size_t>(i)].valid_data) continue;
    const auto* s = static_cast<const skysep_wire_Envelope*>(samples_[static_cast<size_t>(i)]);
    EnvelopeView v;
    v.run_id = s->run_id ? s->run_id : "";
    v.sender = s->sender ? s->sender : "";
    v.writer = WriterId(infos_[static_cast<size_t>(i)].publication_handle);
    v.seq = s->seq;
    v.schema_version = s->schema_version;
    v.payload = {reinterpret_cast<const char*>(s->payload._buffer), s->payload._length};
    fn(v);
    ++count;
  }
  // A large sample's buffer is freed, not kept for the next take: memory comes back after a
  // burst (or a hostile oversized message), at the cost of one allocation per large sample.
  for (int i = 0; i < n; ++i) {
    auto* s = static_cast<skysep_wire_Envelope*>(samples_[static_cast<size_t>(i)]);
    if (s->payload._maximum > kKeepSampleBufferBytes) {
      dds_sample_free(s, &skysep_wire_Envelope_desc, DDS_FREE_CONTENTS);
      std::memset(s, 0, sizeof(*s));
    }
  }
  return count;
}

uint64_t EnvelopeReader::WriterId(uint64_t handle) {
  if (auto it = writer_ids_.find(handle); it != writer_ids_.end()) return it->second;
  const uint64_t fresh = writer_ids_.size() + 1;
  uint64_t id = fresh;
  // NULL when the writer is no longer matched (its samples outlive it): then the handle alone.
  if (dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(reader_, handle)) {
    std::array<uint8_t, 16> guid;
    std::memcpy(guid.data(), e->key.v, guid.size());
    dds_builtintopic_free_endpoint(e);
    id = guid_ids_.try_emplace(guid, fresh).first->second;
  }
  writer_ids_.emplace(handle, id);
  return id;
}

bool EnvelopeReader::WaitForWriters(int n, std::chrono::milliseconds timeout) const {
  return WaitMatched(reader_, false, n, timeout);
}

}  // namespace skysep::dds
