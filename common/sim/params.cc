#include "common/sim/params.h"

#include <cmath>

namespace skysep::sim {

ProfileDefaults ProfileDefaultsFor(pb::Profile profile) {
  switch (profile) {
    case pb::ATCENV:
      return {10000.0, 0.25, IntrusionPenalty::kPerIntruder, 10000.0, ObsLayout::kAtcenv};
    case pb::PAPER:
    default:
      return {9260.0, 0.10, IntrusionPenalty::kBoolean, 9260.0, ObsLayout::kPaper};
  }
}

const char* ProfileName(pb::Profile profile) { return profile == pb::ATCENV ? "atcenv" : "paper"; }

void ValidateEnvConfig(const pb::EnvConfig& c, ConfigErrors* errors) {
  errors->Require(c.num_aircraft() >= 1 && c.num_aircraft() <= 1000, "env.num_aircraft",
                  c.num_aircraft(), "must be in [1, 1000]");
  if (c.has_num_aircraft_min() || c.has_num_aircraft_max()) {
    errors->Require(
        c.has_num_aircraft_min() && c.has_num_aircraft_max(),
        c.has_num_aircraft_min() ? "env.num_aircraft_min" : "env.num_aircraft_max",
        c.has_num_aircraft_min() ? c.num_aircraft_min() : c.num_aircraft_max(),
        "needs its partner: set env.num_aircraft_min and env.num_aircraft_max together");
    if (c.has_num_aircraft_min() && c.has_num_aircraft_max()) {
      errors->Require(c.num_aircraft_min() >= 1 && c.num_aircraft_min() <= 1000,
                      "env.num_aircraft_min", c.num_aircraft_min(), "must be in [1, 1000]");
      errors->Require(
          c.num_aircraft_max() >= c.num_aircraft_min() && c.num_aircraft_max() <= 1000,
          "env.num_aircraft_max", c.num_aircraft_max(),
          fmt::format("must be in [env.num_aircraft_min ({}), 1000]", c.num_aircraft_min()));
      errors->Require(c.num_aircraft() == c.num_aircraft_max(), "env.num_aircraft",
                      c.num_aircraft(),
                      fmt::format("must equal env.num_aircraft_max ({}) with a range (it is set "
                                  "from it when the config is built)",
                                  c.num_aircraft_max()));
    }
  }
  errors->Require(c.episode_steps() >= 1 && c.episode_steps() <= 1000000, "env.episode_steps",
                  c.episode_steps(), "must be in [1, 1000000]");
  errors->Require(c.dt_s() > 0 && c.dt_s() <= 3600, "env.dt_s", c.dt_s(),
                  "must be in (0, 3600] seconds");
  errors->Require(c.airspace_area_m2() > 0 && c.airspace_area_m2() <= 1e14, "env.airspace_area_m2",
                  c.airspace_area_m2(), "must be in (0, 1e14] m^2");
  if (c.has_area_margin()) {
    errors->Require(c.area_margin() >= 0 && c.area_margin() < 10, "env.area_margin",
                    c.area_margin(), "must be in [0, 10)");
  }
  if (c.has_separation_m()) {
    errors->Require(c.separation_m() > 0 && c.separation_m() <= 1e6, "env.separation_m",
                    c.separation_m(), "must be in (0, 1e6] m");
  }
  errors->Require(c.max_heading_change_deg() > 0 && c.max_heading_change_deg() <= 180,
                  "env.max_heading_change_deg", c.max_heading_change_deg(), "must be in (0, 180]");
  errors->Require(c.max_speed_change_mps() >= 0, "env.max_speed_change_mps",
                  c.max_speed_change_mps(), "must be >= 0");
  errors->Require(c.max_bank_deg() >= 0 && c.max_bank_deg() <= 80, "env.max_bank_deg",
                  c.max_bank_deg(), "must be in [0, 80] (0 = no turn-rate limit)");
  errors->Require(c.min_speed_mps() > 0, "env.min_speed_mps", c.min_speed_mps(), "must be > 0");
  errors->Require(c.max_speed_mps() >= c.min_speed_mps(), "env.max_speed_mps", c.max_speed_mps(),
                  fmt::format("must be >= env.min_speed_mps ({})", c.min_speed_mps()));
  errors->Require(c.drift_weight() <= 0, "env.drift_weight", c.drift_weight(),
                  "must be <= 0 (the reward is a cost)");
  errors->Require(c.intrusion_weight() <= 0, "env.intrusion_weight", c.intrusion_weight(),
                  "must be <= 0 (the reward is a cost)");
}

void FillProfileDefaults(pb::EnvConfig* c) {
  const ProfileDefaults d = ProfileDefaultsFor(c->profile());
  if (!c->has_area_margin()) c->set_area_margin(d.area_margin);
  if (!c->has_separation_m()) c->set_separation_m(d.separation_m);
  if (c->has_num_aircraft_max()) c->set_num_aircraft(c->num_aircraft_max());
}

EnvParams ResolveEnvParams(const pb::EnvConfig& c) {
  ConfigErrors errors;
  ValidateEnvConfig(c, &errors);
  errors.ThrowIfAny();
  const ProfileDefaults d = ProfileDefaultsFor(c.profile());
  EnvParams p;
  p.profile = c.profile();
  p.num_aircraft = c.num_aircraft();
  p.num_aircraft_min = c.has_num_aircraft_min() ? c.num_aircraft_min() : 0;
  p.episode_steps = c.episode_steps();
  p.dt_s = c.dt_s();
  p.area_m2 = c.airspace_area_m2();
  p.area_margin = c.has_area_margin() ? c.area_margin() : d.area_margin;
  p.separation_m = c.has_separation_m() ? c.separation_m() : d.separation_m;
  // A user-set separation also sets the spawn distance, so starts stay intrusion-free.
  p.spawn_distance_m = c.has_separation_m() ? c.separation_m() : d.spawn_distance_m;
  p.max_heading_change_rad = c.max_heading_change_deg() * M_PI / 180.0;
  p.max_speed_change_mps = c.max_speed_change_mps();
  p.max_bank_rad = c.max_bank_deg() * M_PI / 180.0;
  p.min_speed_mps = c.min_speed_mps();
  p.max_speed_mps = c.max_speed_mps();
  p.drift_weight = c.drift_weight();
  p.intrusion_weight = c.intrusion_weight();
  p.intrusion = d.intrusion;
  p.obs_layout = d.obs_layout;
  return p;
}

}  // namespace skysep::sim
