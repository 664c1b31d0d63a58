// What a checkpoint holds besides its networks, and the names of a run's checkpoint files:
// without LibTorch, for code that only finds, reads or describes checkpoints. checkpoint.h
// writes them and loads their networks.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/sim/rng.h"
#include "proto/config.pb.h"
#include "proto/normstats.pb.h"

namespace skysep::learner {

inline constexpr const char* kCheckpointFile = "checkpoint.skyckpt";
// Written beside every checkpoint: what it is, in words (JSON), for people and scripts.
inline constexpr const char* kMetadataFile = "metadata.json";
// Written beside every checkpoint: the same file with the actor alone (no critics, optimiser
// states or alpha), which eval --policy checkpoint:FILE and skysep.load_policy read; a run
// cannot resume from it.
inline constexpr const char* kActorFile = "actor.skyckpt";

struct TrainCounters {
  int64_t episodes = 0;   // finished episodes, all envs
  int64_t env_steps = 0;  // joint steps, all envs
  int64_t updates = 0;
};

struct CheckpointMeta {
  pb::Config config;
  pb::NormStats normstats;
  TrainCounters counters;
  std::vector<sim::Rng::State> env_rng;
  sim::Rng::State sample_rng{};
  std::string torch_rng;  // serialised CPU generator state
};

// Reads and verifies the file (checksum, format); throws Error(kNotFound / kCorrupt).
CheckpointMeta ReadCheckpointMeta(const std::string& path);

// Converts a format-1 checkpoint file (networks as a TorchScript archive) to format 2 in place:
// the archive is read as data (learner/legacy_archive.h: one holding code is refused), each
// tensor matched to the networks the checkpoint's config builds and loaded into them as a
// check before anything is written; the other sections are kept byte for byte. With
// `keep_backup` the old file stays beside it as PATH.format1. A format-2 file is left alone.
// Returns what was done, in a line.
std::string UpgradeCheckpoint(const std::string& path, bool keep_backup);

}  // namespace skysep::learner
