// Checks of what arrives on the bus, before it changes any state: one function per message
// type, each returning "" when the message is acceptable, else a one-line reason naming the
// field, the value and the limit. Sender names are the envelope's ("learner", "replay",
// "actor-<id>"); they are authenticated only with DDS Security, so these checks stop damaged and
// implausible messages, not a participant that forges a plausible one.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

#include "common/step_codec.h"
#include "proto/config.pb.h"
#include "proto/wire.pb.h"

namespace skysep::wire {

// The envelope's schema version (every payload message of proto/wire.proto).
inline constexpr uint32_t kSchemaVersion = 1;
// No run makes 2^40 updates (35 years at 1,000/s): a larger weights version is not trusted.
inline constexpr uint64_t kMaxWeightsVersion = uint64_t{1} << 40;
// Actor ids the CLI accepts (`actor --actor-id`).
inline constexpr uint32_t kMaxActorId = 100000;
// No status reports more than this many of anything per second.
inline constexpr double kMaxRate = 1e12;
// An airspace polygon's vertices in an EpisodeTrajectory.
inline constexpr int kMaxAirspaceVertices = 256;
// An episode's closest pair at most this many separations apart (EpisodeReport).
inline constexpr double kMaxSeparationFrac = 1e6;
// Records in one step batch: one per env plus the final states (actor.num_envs <= 1024).
inline constexpr int kMaxRecordsPerBatch = 2 * 1024;

struct RecordLimits {
  int32_t num_aircraft = 20;  // every record of a run has this many aircraft (at most, with
  int32_t min_aircraft = 0;   // mixed traffic: > 0, and records have min_aircraft or more)
  int32_t episode_steps = 150;
  double max_abs_position_m = 1e8;
  double max_speed_mps = 1e4;
  double max_abs_reward = std::numeric_limits<double>::infinity();  // |r_i| of one step
  // The most r_i of one step can be: rewards are penalties (env's weights are <= 0), so a
  // run's limits say 0 (with float rounding's slack); a positive reward is forged.
  double max_reward = std::numeric_limits<double>::infinity();
};

// "" when `r` is well-formed: known shape, finite values within limits, actions in [-1, 1].
std::string CheckStepRecord(const pb::StepRecord& r, const RecordLimits& limits);

// What one run's messages may hold, from its config.
struct RunLimits {
  RecordLimits record;
  int32_t max_batch_size = 2048;  // learner.batch_size: the most a request may ask for
  int32_t num_learners = 1;       // learner.num_learners: requests name a stream below it
  int32_t num_envs = 1;           // actor.num_envs
  double dt_s = 3600;             // env.dt_s: bounds an episode's aircraft-hours
};
RunLimits RunLimitsFor(const pb::Config& config);

// The actor id of a sender named "actor-<id>", or -1.
int64_t ActorIdOf(std::string_view sender);

// Envelope-level checks of the step records themselves are the replay's (it drops and counts
// single bad records); this checks that the batch is the named actor's.
std::string CheckStepBatch(const pb::StepBatch& m, std::string_view sender, const RunLimits& l);
std::string CheckBatchRequest(const pb::BatchRequest& m, std::string_view sender,
                              const RunLimits& l);
// Shape and content of every transition, and the agent indices.
std::string CheckSampledBatch(const pb::SampledBatch& m, std::string_view sender,
                              const RunLimits& l);
// Finite, within what an episode of this run can score, from the actor it names.
std::string CheckEpisodeReport(const pb::EpisodeReport& m, std::string_view sender,
                               const RunLimits& l);
std::string CheckWeights(const pb::Weights& m, std::string_view sender);
std::string CheckRunControl(const pb::RunControl& m, std::string_view sender);
std::string CheckInsertPermit(const pb::InsertPermit& m, std::string_view sender);
std::string CheckReplayStatus(const pb::ReplayStatus& m, std::string_view sender);
std::string CheckLearnerStatus(const pb::LearnerStatus& m, std::string_view sender);
// From the actor it names, rates and fractions within range.
std::string CheckActorStatus(const pb::ActorStatus& m, std::string_view sender, const RunLimits& l);
// From the actor it names; every array's size consistent with num_aircraft and frames (within the
// run's), positions within range, conflict flags 0 or 1.
std::string CheckEpisodeTrajectory(const pb::EpisodeTrajectory& m, std::string_view sender,
                                   const RunLimits& l);

// The learner group's store: from "learner", a rank of the group (requests: not rank 0, which
// answers itself), keys and values within bounds.
inline constexpr int kMaxStoreKeys = 64;
inline constexpr size_t kMaxStoreKeyBytes = 1024;
inline constexpr size_t kMaxStoreValueBytes = size_t{32} << 10;  // within kSmallMessages
std::string CheckStoreRequest(const pb::StoreRequest& m, std::string_view sender,
                              const RunLimits& l);
std::string CheckStoreReply(const pb::StoreReply& m, std::string_view sender, const RunLimits& l);

}  // namespace skysep::wire
