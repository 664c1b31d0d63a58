// The run's code paths timed in one process, for `skysep bench`.
#pragma once

#include "proto/config.pb.h"

namespace skysep::runtime {

// Milliseconds per update of the distributed runtime's batch path besides the update itself: the
// replay service's sample of learner.batch_size in `mode` and its SampledBatch, the protobuf
// encoding and decoding that DDS carries, and the learner's featurisation (BatchFromWire) for
// architecture `a`. On a table of 400 joint steps from the actor's real code path; at least
// `seconds` and 3 batches.
double BatchPathMs(const pb::Config& base, pb::Architecture a, pb::BatchMode mode, double seconds);

// Milliseconds of one actor step (actor.num_envs envs, one batched inference of architecture
// `a`, step records built), the actor's real code path with its outputs discarded; at least
// `seconds`.
double ActorStepMs(const pb::Config& base, pb::Architecture a, double seconds);

}  // namespace skysep::runtime
