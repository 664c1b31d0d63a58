// The actor's weights as a checksummed blob: what the learner broadcasts (its version is the
// message's, pb::Weights.version) and the actors load.
#pragma once

#include <cstdint>
#include <string>

#include "common/nets/networks.h"

namespace skysep::nets {

// Throws Error(kDiverged) when a parameter of `actor` is not finite.
std::string ExportActorWeights(const Actor& actor);
// Refuses a blob of another architecture or size, or one holding a non-finite value, with
// Error(kInvalidArgument) and a damaged one with Error(kCorrupt); `actor` is then unchanged.
void ImportActorWeights(const std::string& blob, Actor* actor);

}  // namespace skysep::nets
