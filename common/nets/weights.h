// The actor's weights as a versioned, checksummed blob: what the learner broadcasts and the
// actors load.
#pragma once

#include <cstdint>
#include <string>

#include "common/nets/networks.h"

namespace skysep::nets {

std::string ExportActorWeights(const Actor& actor, uint64_t version);
// Throws Error(kDiverged) when a parameter of `actor` is not finite.
// Returns the blob's version. Refuses a blob of another architecture or size, or one holding a
// non-finite value, with Error(kInvalidArgument) and a damaged one with Error(kCorrupt);
// `actor` is then unchanged.
uint64_t ImportActorWeights(const std::string& blob, Actor* actor);

}  // namespace skysep::nets
