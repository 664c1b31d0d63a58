#include "runtime/graph.h"

#include <fmt/format.h>

#include <vector>

#include "actor/trajectory.h"
#include "common/dds_transport.h"

namespace skysep::runtime {

static_assert(kTrajectoryPayloadBytes == actor::kMaxTrajectoryBytes,
              "the trajectories topic's limit is the actor's largest trajectory");
static_assert(kSmallPayloadBytes == dds::kSmallMessages.max_payload_bytes);

std::string_view RoleName(Role role) {
  switch (role) {
    case Role::kLearner:
      return "learner";
    case Role::kReplay:
      return "replay";
    case Role::kActor:
      return "actor";
    case Role::kMonitor:
      return "monitor";
  }
  return "?";
}

std::optional<Role> RoleNamed(std::string_view name) {
  for (Role r : kRoles) {
    if (RoleName(r) == name) return r;
  }
  return std::nullopt;
}

std::string SenderName(Role role, uint32_t index) {
  if (role == Role::kActor) return "actor-" + std::to_string(index);
  return std::string(RoleName(role));
}

std::string CheckEdge(Role role, const TopicInfo& topic, bool publish) {
  if ((publish ? topic.publishers : topic.readers).Has(role)) return "";
  return fmt::format("the {} role does not {} {} (runtime/graph.h)", RoleName(role),
                     publish ? "publish" : "read", topic.name);
}

namespace {

// "steps" for skysep/steps.
std::string ShortName(const TopicInfo& t) {
  return std::string(t.name.substr(t.name.find('/') + 1));
}

// "steps", "batches batches/*": a topic as the permissions name it.
std::string GrantNames(const TopicInfo& t) {
  const std::string n = ShortName(t);
  return t.per_rank ? n + " " + n + "/*" : n;
}

std::string Join(const std::vector<std::string>& parts, const char* sep) {
  std::string out;
  for (const auto& p : parts) out += (out.empty() ? "" : sep) + p;
  return out;
}

std::vector<std::string> TopicsOf(Role role, bool publish, bool grant_names) {
  std::vector<std::string> out;
  for (const TopicInfo& t : kTopics) {
    if (!(publish ? t.publishers : t.readers).Has(role)) continue;
    out.push_back(grant_names ? GrantNames(t) : ShortName(t));
  }
  return out;
}

}  // namespace

std::string GrantLines() {
  std::string out;
  for (Role r : kRoles) {
    out += fmt::format("  grant {} \"{}\" \"{}\"\n", RoleName(r),
                       Join(TopicsOf(r, true, true), " "), Join(TopicsOf(r, false, true), " "));
  }
  return out;
}

std::string TopicTableMarkdown() {
  std::string out = "| topic | message | QoS | from -> to |\n|---|---|---|---|\n";
  for (const TopicInfo& t : kTopics) {
    out += fmt::format("| {}{} | {} | {} | {} |\n", t.name,
                       t.per_rank ? ", " + std::string(t.name) + "/R" : "", t.message,
                       dds::TopicQosDescription(t.kind), t.flow);
  }
  return out;
}

std::string RoleTableMarkdown() {
  std::string out = "| role (certificate CN) | publishes | reads |\n|---|---|---|\n";
  for (Role r : kRoles) {
    const auto pub = TopicsOf(r, true, false);
    const auto read = TopicsOf(r, false, false);
    out +=
        fmt::format("| `{}` | {} | {} |\n", RoleName(r), pub.empty() ? "nothing" : Join(pub, ", "),
                    read.empty() ? "nothing" : Join(read, ", "));
  }
  return out;
}

}  // namespace skysep::runtime
