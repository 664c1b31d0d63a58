// The actor's weights as a versioned, checksummed blob: what the learner broadcasts and the
// actors load.
#pragma once

#include <cstdint>
#include <string>

#include "common/nets/networks.h"

namespace skysep::nets {

std::string ExportActorWeights(const Actor& actor, uint64_t version);
// Returns the blob's version. Refuses a blob of another architecture or size with
// Error(kInvalidArgument) and a damaged one with Error(kCorrupt); `actor` is then unchanged
// or, for a damaged payload that fails mid-load, must not be used.
uint64_t ImportActorWeights(const std::string& blob, Actor* actor);

}  // namespace skysep::nets
