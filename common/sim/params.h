// Simulator parameters resolved from the env config and its profile.
//
// Profiles: every difference between `paper` (the paper's text) and `atcenv` (the authors'
// published code, ../shared/spec/atcenv-reference.md) is a field of ProfileDefaults and is set
// in one place, ProfileDefaultsFor():
//
// | field                | paper                 | atcenv                            |
// |----------------------|-----------------------|-----------------------------------|
// | separation_m         | 9,260 (5 NM)          | 10,000                            |
// | area_margin          | 0.10                  | 0.25                              |
// | intrusion            | -1 if any intruder    | -1 per intruder                   |
// | spawn_distance_m     | = separation (9,260)  | 10,000                            |
// | obs_layout           | Tables I/II (19, 18)  | BasicAbs/LocalNoTrack (18, 18)    |
// | abs_fnn scaling      | z-score of 19 values  | the code's overlapping divisions  |
// | rel_fnn scaling      | z-score, estimated    | published LocalNoTrack constants  |
//
// Shared: 5 s step, 150 steps, +-25 deg / +-50 m/s per step, speeds in [200, 250] m/s, drift
// weight -0.1 per radian, spawn budget of 250 rejections per airspace and 50 airspaces.
#pragma once

#include "common/config.h"

namespace skysep::sim {

enum class IntrusionPenalty {
  kBoolean,      // -1 when at least one aircraft is closer than the separation
  kPerIntruder,  // -1 for each aircraft closer than the separation
};

// Observation conventions (layouts, frames, widths); see common/sim/observation.h.
enum class ObsLayout {
  kPaper,   // the paper's Tables I and II
  kAtcenv,  // the published code's BasicAbs and LocalNoTrack
};

struct ProfileDefaults {
  double separation_m;
  double area_margin;
  IntrusionPenalty intrusion;
  double spawn_distance_m;
  ObsLayout obs_layout;
};

ProfileDefaults ProfileDefaultsFor(pb::Profile profile);
const char* ProfileName(pb::Profile profile);

// Everything the simulator needs, in SI units (metres, seconds, radians, m/s).
struct EnvParams {
  pb::Profile profile = pb::PAPER;
  int num_aircraft = 20;     // per episode, or the largest count with a range
  int num_aircraft_min = 0;  // > 0: each episode draws its count from [min, num_aircraft]
  bool mixed_traffic() const { return num_aircraft_min > 0 && num_aircraft_min < num_aircraft; }
  int min_aircraft() const { return mixed_traffic() ? num_aircraft_min : num_aircraft; }
  int episode_steps = 150;
  double dt_s = 5.0;
  double area_m2 = 1e10;
  double area_margin = 0.10;
  double separation_m = 9260.0;
  double spawn_distance_m = 9260.0;
  double max_heading_change_rad = 0.4363323129985824;
  double max_speed_change_mps = 50.0;
  // > 0: a step turns at most g tan(max_bank_rad) / speed x dt_s (BlueSky's bank-limited turn).
  double max_bank_rad = 0.0;
  double min_speed_mps = 200.0;
  double max_speed_mps = 250.0;
  double drift_weight = -0.1;
  double intrusion_weight = -1.0;
  IntrusionPenalty intrusion = IntrusionPenalty::kBoolean;
  ObsLayout obs_layout = ObsLayout::kPaper;
  // Rejected spawn candidates allowed per airspace for up to 20 aircraft (the published code's
  // 250 for its 20), and proportionally more beyond: at one density, the expected rejections
  // per aircraft stay the same (SpawnRejectionBudget).
  int spawn_rejections_per_airspace = 250;
  int spawn_airspace_attempts = 50;
  // Target = a boundary point scaled by this about the origin (the published code: 10).
  double target_scale = 10.0;
  // Near mid-air collision radius of the safety measures (SafetyMetrics::nmac_events); not a
  // config field: `skysep stress --nmac-radius` sets it.
  double nmac_radius_m = 150.0;
};

// Rules of the env section.
void ValidateEnvConfig(const pb::EnvConfig& c, ConfigErrors* errors);

// Sets the fields whose defaults depend on the profile (area_margin, separation_m) when unset.
void FillProfileDefaults(pb::EnvConfig* c);

// Validates `c` (throws Error(kInvalidArgument) naming each bad field) and resolves the
// profile's values for unset fields.
EnvParams ResolveEnvParams(const pb::EnvConfig& c);

}  // namespace skysep::sim
