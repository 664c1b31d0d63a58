// Random scenarios: a convex airspace and N aircraft placed inside it without intrusions.
#pragma once

#include "common/sim/params.h"
#include "common/sim/rng.h"
#include "common/sim/scene.h"

namespace skysep::sim {

// The convex hull of points drawn uniformly in a disc of area area_m2 * (1 + margin), grown one
// point at a time until its area reaches area_m2 / (1 + margin).
Polygon RandomAirspace(const EnvParams& params, Rng* rng);

// A full scenario: airspace, then aircraft one candidate at a time (position uniform in the
// airspace by rejection from its bounding box; target = a uniform boundary point scaled by
// target_scale about the origin; speed uniform in [min, max]; track pointing at the target).
// A candidate strictly closer than spawn_distance_m to an accepted aircraft is rejected; after
// SpawnRejectionBudget(params) rejections a new airspace is drawn, at most
// spawn_airspace_attempts times. Throws Error(kInvalidArgument) when no scenario fits, naming
// the aircraft count, the separation and the area.
Scene GenerateScenario(const EnvParams& params, Rng* rng);

// Rejections allowed per airspace: spawn_rejections_per_airspace up to 20 aircraft (as the
// published code, whose scenarios have 20), scaled by num_aircraft / 20 beyond.
int SpawnRejectionBudget(const EnvParams& params);

}  // namespace skysep::sim
