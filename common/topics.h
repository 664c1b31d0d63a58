// The run's DDS topics, each with its message and QoS kind (common/dds.h). Every topic lives in
// the partition named by the run id, so runs sharing a domain do not see each other.
//
// | topic | message (proto/wire.proto) | QoS | from -> to |
// |---|---|---|---|
// | skysep/steps | StepBatch | data | actors -> replay |
// | skysep/episodes | EpisodeReport | data | actors -> learner, monitor |
// | skysep/weights | Weights | latest | learner -> actors |
// | skysep/batch_requests | BatchRequest | data | learner -> replay |
// | skysep/batches | SampledBatch | data | replay -> learner |
// | skysep/control | RunControl | latest | learner -> everyone |
// | skysep/permit | InsertPermit | latest | replay -> actors |
// | skysep/status/replay | ReplayStatus | status | replay -> monitor |
// | skysep/status/learner | LearnerStatus | status | learner -> monitor |
// | skysep/status/actor | ActorStatus | status | actors -> monitor |
// | skysep/trajectories | EpisodeTrajectory | latest | actor 0 -> monitor |
// | skysep/learner_store | StoreRequest | data | learner ranks 1.. -> learner rank 0 |
// | skysep/learner_store/reply | StoreReply | data | learner rank 0 -> learner ranks 1.. |
#pragma once

#include <string>

namespace skysep::topics {

inline constexpr const char* kSteps = "skysep/steps";
inline constexpr const char* kEpisodes = "skysep/episodes";
inline constexpr const char* kWeights = "skysep/weights";
inline constexpr const char* kBatchRequests = "skysep/batch_requests";
// Sampled batches for learner rank R: kBatches for rank 0 (and a single learner),
// kBatches + "/R" for the others, so each rank receives its own batches only.
inline constexpr const char* kBatches = "skysep/batches";
inline std::string BatchesTopic(int rank) {
  return rank == 0 ? std::string(kBatches) : std::string(kBatches) + "/" + std::to_string(rank);
}
inline constexpr const char* kControl = "skysep/control";
inline constexpr const char* kPermit = "skysep/permit";
inline constexpr const char* kReplayStatus = "skysep/status/replay";
inline constexpr const char* kLearnerStatus = "skysep/status/learner";
inline constexpr const char* kActorStatus = "skysep/status/actor";
// One finished episode's states (actor.trajectory_every_episodes), up to 1 MB each.
inline constexpr const char* kTrajectories = "skysep/trajectories";
// The data-parallel learner group's rendezvous store (learner/bus_store.h).
inline constexpr const char* kLearnerStore = "skysep/learner_store";
inline constexpr const char* kLearnerStoreReply = "skysep/learner_store/reply";

}  // namespace skysep::topics
