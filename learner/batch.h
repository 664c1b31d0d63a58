// Learner batches sampled from the replay table and featurised for the networks.
#pragma once

#include <optional>

#include "common/nets/featurize.h"
#include "learner/sac.h"
#include "proto/wire.pb.h"
#include "replay/scene_buffer.h"

namespace skysep::learner {

// `batch_size` joint steps (every aircraft of each) or agent rows, uniformly; nullopt while the
// table holds no transition. Also reports the mean policy version of the sampled records.
struct SampledBatch {
  Batch batch;
  double mean_policy_version = 0;
};
std::optional<SampledBatch> SampleBatch(const replay::SceneBuffer& buffer,
                                        const nets::Featurizer& featurizer, pb::BatchMode mode,
                                        int batch_size, sim::Rng* rng);

// The learner batch of a batch sampled by the replay service (proto/wire.proto). Throws
// Error(kInvalidArgument) when its shape is inconsistent.
SampledBatch BatchFromWire(const pb::SampledBatch& wire, const nets::Featurizer& featurizer);

}  // namespace skysep::learner
