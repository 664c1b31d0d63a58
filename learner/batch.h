// The learner's batch of a batch sampled by the replay service, featurised for the networks.
#pragma once

#include "common/nets/featurize.h"
#include "learner/sac.h"
#include "proto/wire.pb.h"

namespace skysep::learner {

// A batch ready for Sac::Update, with the mean policy version of the records it came from.
struct TrainingBatch {
  Batch batch;
  double mean_policy_version = 0;
};

// `wire` must have passed wire::CheckSampledBatch (the learner's subscriber checks every batch
// on arrival) or come from a ReplayService: its shapes are not checked again here.
TrainingBatch BatchFromWire(const pb::SampledBatch& wire, const nets::Featurizer& featurizer);

}  // namespace skysep::learner
