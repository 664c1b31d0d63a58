// The run graph: the roles of a run and every DDS topic between them, declared once. Each topic
// has its message, QoS kind, size limit, and the roles that publish and read it; the endpoints
// (runtime/bus.h), the DDS permissions (make-credentials.sh's grants) and the topic tables of
// the README and docs/security.md are derived from it (`skysep topics`), and tests hold every
// derived copy to it. Every topic lives in the partition named by the run id, so runs sharing
// a domain do not see each other.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>

#include "common/dds.h"

namespace skysep::pb {
class StepBatch;
class EpisodeReport;
class Weights;
class BatchRequest;
class SampledBatch;
class RunControl;
class InsertPermit;
class ReplayStatus;
class LearnerStatus;
class ActorStatus;
class EpisodeTrajectory;
class StoreRequest;
class StoreReply;
}  // namespace skysep::pb

namespace skysep::runtime {

// A process's part in a run; its name is its DDS identity (certificate CN, permissions grant).
enum class Role : uint8_t { kLearner, kReplay, kActor, kMonitor };
inline constexpr std::array<Role, 4> kRoles{Role::kLearner, Role::kReplay, Role::kActor,
                                            Role::kMonitor};
std::string_view RoleName(Role role);
std::optional<Role> RoleNamed(std::string_view name);
// The name a process of `role` puts on what it sends: "actor-<index>" for actors, the role's
// name for the others (learner ranks share "learner").
std::string SenderName(Role role, uint32_t index = 0);

class Roles {
 public:
  constexpr Roles(std::initializer_list<Role> roles) {
    for (Role r : roles) bits_ |= Bit(r);
  }
  constexpr bool Has(Role r) const { return (bits_ & Bit(r)) != 0; }
  constexpr bool empty() const { return bits_ == 0; }

 private:
  static constexpr uint8_t Bit(Role r) { return static_cast<uint8_t>(1u << static_cast<int>(r)); }
  uint8_t bits_ = 0;
};

// Payload limits: anything above is refused before it is parsed.
inline constexpr size_t kSmallPayloadBytes = size_t{64} << 10;  // requests, reports, status
inline constexpr size_t kTrajectoryPayloadBytes = size_t{1} << 20;
// The domain's sample limit (the participant's max_sample_bytes).
inline constexpr size_t kDomainPayloadBytes = 0;

struct TopicInfo {
  std::string_view name;
  std::string_view message;  // its proto message (proto/wire.proto, proto/status.proto)
  dds::TopicKind kind;
  size_t max_payload_bytes;  // or kDomainPayloadBytes
  Roles publishers;
  Roles readers;
  bool per_rank;          // learner rank R >= 1 has its own, "<name>/R"
  std::string_view flow;  // who sends to whom, for the tables
};

// A table, one topic a row: kept as laid out.
// clang-format off
inline constexpr std::array<TopicInfo, 13> kTopics{{
    {"skysep/steps", "StepBatch", dds::TopicKind::kData, kDomainPayloadBytes, {Role::kActor},
     {Role::kReplay}, false, "actors -> replay"},
    {"skysep/episodes", "EpisodeReport", dds::TopicKind::kData, kSmallPayloadBytes,
     {Role::kActor}, {Role::kLearner, Role::kMonitor}, false, "actors -> learner, monitors"},
    {"skysep/weights", "Weights", dds::TopicKind::kLatest, kDomainPayloadBytes, {Role::kLearner},
     {Role::kActor}, false, "learner -> actors"},
    {"skysep/batch_requests", "BatchRequest", dds::TopicKind::kData, kSmallPayloadBytes,
     {Role::kLearner}, {Role::kReplay}, false, "learner ranks -> replay"},
    {"skysep/batches", "SampledBatch", dds::TopicKind::kData, kDomainPayloadBytes,
     {Role::kReplay}, {Role::kLearner}, true,
     "replay -> learner (rank R >= 1 of data-parallel learners: its own)"},
    {"skysep/control", "RunControl", dds::TopicKind::kLatest, kSmallPayloadBytes,
     {Role::kLearner}, {Role::kLearner, Role::kReplay, Role::kActor, Role::kMonitor}, false,
     "learner -> everyone"},
    {"skysep/permit", "InsertPermit", dds::TopicKind::kLatest, kSmallPayloadBytes,
     {Role::kReplay}, {Role::kActor}, false, "replay -> actors"},
    {"skysep/status/replay", "ReplayStatus", dds::TopicKind::kStatus, kSmallPayloadBytes,
     {Role::kReplay}, {Role::kLearner, Role::kMonitor}, false, "replay -> learner, monitors"},
    {"skysep/status/learner", "LearnerStatus", dds::TopicKind::kStatus, kSmallPayloadBytes,
     {Role::kLearner}, {Role::kMonitor}, false, "learner -> monitors"},
    {"skysep/status/actor", "ActorStatus", dds::TopicKind::kStatus, kSmallPayloadBytes,
     {Role::kActor}, {Role::kLearner, Role::kMonitor}, false, "actors -> learner, monitors"},
    {"skysep/trajectories", "EpisodeTrajectory", dds::TopicKind::kLatest, kTrajectoryPayloadBytes,
     {Role::kActor}, {Role::kMonitor}, false, "actor 0 -> monitors"},
    {"skysep/learner_store", "StoreRequest", dds::TopicKind::kData, kSmallPayloadBytes,
     {Role::kLearner}, {Role::kLearner}, false, "learner ranks 1.. -> rank 0 (rendezvous)"},
    {"skysep/learner_store/reply", "StoreReply", dds::TopicKind::kData, kSmallPayloadBytes,
     {Role::kLearner}, {Role::kLearner}, false, "learner rank 0 -> ranks 1.."},
}};
// clang-format on

// The topic named `name`; naming none is a compile error where it is evaluated at compile time.
consteval const TopicInfo& TopicNamed(std::string_view name) {
  for (const TopicInfo& t : kTopics) {
    if (t.name == name) return t;
  }
  throw "no such topic in runtime::kTopics";
}

// A topic with its message type: what the bus opens endpoints by, so that a message, its QoS
// kind and its size limit cannot be paired wrongly.
template <class M>
struct Topic {
  const TopicInfo& info;
  // The topic of learner rank `rank` (per-rank topics only differ).
  std::string Name(int rank = 0) const {
    return info.per_rank && rank > 0 ? std::string(info.name) + "/" + std::to_string(rank)
                                     : std::string(info.name);
  }
};

inline constexpr Topic<pb::StepBatch> kSteps{TopicNamed("skysep/steps")};
inline constexpr Topic<pb::EpisodeReport> kEpisodes{TopicNamed("skysep/episodes")};
inline constexpr Topic<pb::Weights> kWeights{TopicNamed("skysep/weights")};
inline constexpr Topic<pb::BatchRequest> kBatchRequests{TopicNamed("skysep/batch_requests")};
inline constexpr Topic<pb::SampledBatch> kBatches{TopicNamed("skysep/batches")};
inline constexpr Topic<pb::RunControl> kControl{TopicNamed("skysep/control")};
inline constexpr Topic<pb::InsertPermit> kPermit{TopicNamed("skysep/permit")};
inline constexpr Topic<pb::ReplayStatus> kReplayStatus{TopicNamed("skysep/status/replay")};
inline constexpr Topic<pb::LearnerStatus> kLearnerStatus{TopicNamed("skysep/status/learner")};
inline constexpr Topic<pb::ActorStatus> kActorStatus{TopicNamed("skysep/status/actor")};
inline constexpr Topic<pb::EpisodeTrajectory> kTrajectories{TopicNamed("skysep/trajectories")};
inline constexpr Topic<pb::StoreRequest> kLearnerStore{TopicNamed("skysep/learner_store")};
inline constexpr Topic<pb::StoreReply> kLearnerStoreReply{TopicNamed("skysep/learner_store/reply")};

// Empty when `role` may publish (`publish`) or read `topic`; else why not, naming both.
std::string CheckEdge(Role role, const TopicInfo& topic, bool publish);

// The derived copies. Grants: the permissions' lines of deploy/security/make-credentials.sh
// (`grant ROLE "PUBLISHED" "READ"`, topic names without "skysep/", per-rank topics also as
// "<name>/*"). Tables: the README's (topic, message, QoS, flow) and docs/security.md's (role,
// publishes, reads), in Markdown.
std::string GrantLines();
std::string TopicTableMarkdown();
std::string RoleTableMarkdown();

}  // namespace skysep::runtime
