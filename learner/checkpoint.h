// Checkpoints: networks, optimiser states, alpha, counters, RNG states, the normalisation and
// the config, in one checksummed file (common/checkpoint_file.h).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/nets/featurize.h"
#include "learner/checkpoint_meta.h"
#include "common/sim/normalization.h"
#include "common/sim/rng.h"
#include "learner/sac.h"
#include "proto/config.pb.h"
#include "proto/normstats.pb.h"

namespace skysep::learner {

// Writes the checkpoint, then actor.skyckpt and metadata.json in the same directory.
void SaveCheckpoint(const std::string& path, const CheckpointMeta& meta, const Sac& sac);

// The checkpoint's description: skysep version and commit, architecture, algorithm, network
// set and spec, profile, observation, aircraft, batch, precision as resolved and why, CPU model
// and its bf16 flags, seed, episodes, env steps, updates, and an FNV-1a hash of the config text.
std::string CheckpointMetadataJson(const CheckpointMeta& meta, const Sac& sac,
                                   const std::string& checkpoint_name,
                                   const std::string& config_text);

// Loads the networks and optimiser states into `sac`; throws Error(kInvalidArgument) when the
// checkpoint's networks differ from `sac`'s (architecture, sizes) or it holds the actor alone,
// and Error(kCorrupt) when the model section does not load.
void LoadCheckpointModel(const std::string& path, Sac* sac);

// Loads only the actor (for evaluation).
void LoadCheckpointActor(const std::string& path, nets::Actor* actor);

// A checkpoint's actor made ready to act on scenes of `params`: the network with the
// checkpoint's normalisation and a featurizer for its architecture. Throws what
// ReadCheckpointMeta and LoadCheckpointActor throw, and Error(kCorrupt) when the checkpoint's
// normalisation does not fit `params`.
struct LoadedActor {
  CheckpointMeta meta;
  std::unique_ptr<sim::Normalizer> normalizer;
  std::unique_ptr<nets::Featurizer> featurizer;  // reads *normalizer
  nets::Actor actor{nullptr};
};
// `attention_k` >= 0 replaces the checkpoint's learner.attention_k (the keys a transformer or
// rel-gru reads; no weight depends on it); -1 keeps it.
LoadedActor LoadActorFor(const std::string& path, const sim::EnvParams& params,
                         int64_t attention_k = -1);

}  // namespace skysep::learner
