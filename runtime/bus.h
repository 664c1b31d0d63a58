// A run's DDS endpoints, opened from the run graph (runtime/graph.h): the topic's message type,
// QoS kind and size limit come from there, and a role opens only the endpoints the graph gives
// it (anything else is a programming error, thrown before DDS is asked).
#pragma once

#include <memory>
#include <string>
#include <type_traits>
#include <utility>

#include "common/dds_transport.h"
#include "common/error.h"
#include "runtime/graph.h"

namespace skysep::runtime {

// Throws Error(kInternal) naming the role and the topic where CheckEdge says no.
void RequireEdge(Role role, const TopicInfo& topic, bool publish);

// The subscriber limits of `topic` on participant `p` (its domain's sample limit for the topics
// of large messages).
dds::TopicLimits LimitsOf(const dds::Participant& p, const TopicInfo& topic);

template <class M>
std::unique_ptr<dds::DdsPublisher<M>> OpenWriter(const dds::Participant& p, Role role,
                                                 const Topic<M>& topic, const std::string& run_id,
                                                 const std::string& sender, int rank = 0) {
  RequireEdge(role, topic.info, /*publish=*/true);
  return std::make_unique<dds::DdsPublisher<M>>(p, topic.Name(rank), topic.info.kind, run_id,
                                                sender);
}

// `run_id` "*": every run on the domain (monitors). `check`: the content check (wire_checks.h).
template <class M>
std::unique_ptr<dds::DdsSubscriber<M>> OpenReader(const dds::Participant& p, Role role,
                                                  const Topic<M>& topic, const std::string& run_id,
                                                  std::type_identity_t<dds::Validator<M>> check,
                                                  int rank = 0) {
  RequireEdge(role, topic.info, /*publish=*/false);
  return std::make_unique<dds::DdsSubscriber<M>>(p, topic.Name(rank), topic.info.kind, run_id,
                                                 LimitsOf(p, topic.info), std::move(check));
}

}  // namespace skysep::runtime
