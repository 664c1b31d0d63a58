#include "runtime/endpoints.h"

namespace skysep::runtime {
namespace {

template <class M>
dds::Validator<M> Bind(std::string (*check)(const M&, std::string_view, const wire::RunLimits&),
                       const wire::RunLimits& l) {
  return [check, l](const M& m, std::string_view sender) { return check(m, sender, l); };
}
template <class M>
dds::Validator<M> Bind(std::string (*check)(const M&, std::string_view), const wire::RunLimits&) {
  return [check](const M& m, std::string_view sender) { return check(m, sender); };
}

}  // namespace

#define SKYSEP_CHECK_OF(Message, check)                                                      \
  dds::Validator<pb::Message> CheckOf(const Topic<pb::Message>&, const wire::RunLimits& l) { \
    return Bind(&wire::check, l);                                                            \
  }
SKYSEP_CHECK_OF(StepBatch, CheckStepBatch)
SKYSEP_CHECK_OF(EpisodeReport, CheckEpisodeReport)
SKYSEP_CHECK_OF(Weights, CheckWeights)
SKYSEP_CHECK_OF(BatchRequest, CheckBatchRequest)
SKYSEP_CHECK_OF(SampledBatch, CheckSampledBatch)
SKYSEP_CHECK_OF(RunControl, CheckRunControl)
SKYSEP_CHECK_OF(InsertPermit, CheckInsertPermit)
SKYSEP_CHECK_OF(ReplayStatus, CheckReplayStatus)
SKYSEP_CHECK_OF(LearnerStatus, CheckLearnerStatus)
SKYSEP_CHECK_OF(ActorStatus, CheckActorStatus)
SKYSEP_CHECK_OF(EpisodeTrajectory, CheckEpisodeTrajectory)
SKYSEP_CHECK_OF(StoreRequest, CheckStoreRequest)
SKYSEP_CHECK_OF(StoreReply, CheckStoreReply)
#undef SKYSEP_CHECK_OF

}  // namespace skysep::runtime
