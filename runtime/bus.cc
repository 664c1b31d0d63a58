#include "runtime/bus.h"

namespace skysep::runtime {

void RequireEdge(Role role, const TopicInfo& topic, bool publish) {
  const std::string why = CheckEdge(role, topic, publish);
  if (!why.empty()) throw Error(ErrorCode::kInternal, why);
}

dds::TopicLimits LimitsOf(const dds::Participant& p, const TopicInfo& topic) {
  return dds::TopicLimits{1, topic.max_payload_bytes == kDomainPayloadBytes
                                 ? p.max_sample_bytes()
                                 : topic.max_payload_bytes};
}

}  // namespace skysep::runtime
