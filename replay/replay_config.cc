#include "replay/replay_config.h"

namespace skysep::replay {

void ValidateReplayConfig(const pb::ReplayConfig& c, ConfigErrors* errors) {
  errors->Require(c.capacity_transitions() >= 1 && c.capacity_transitions() <= 2000000000,
                  "replay.capacity_transitions", c.capacity_transitions(), "must be in [1, 2e9]");
  errors->Require(c.min_size_transitions() >= 1, "replay.min_size_transitions",
                  c.min_size_transitions(), "must be >= 1");
  errors->Require(
      c.min_size_transitions() <= c.capacity_transitions(), "replay.min_size_transitions",
      c.min_size_transitions(),
      fmt::format("must be <= replay.capacity_transitions ({})", c.capacity_transitions()));
  errors->Require(c.samples_per_insert() >= 0 || c.samples_per_insert() == -1,
                  "replay.samples_per_insert", c.samples_per_insert(),
                  "must be >= 0 (0 = unthrottled) or -1 (the learner's ratio)");
  errors->Require(c.snapshot_every_s() == 0 || c.snapshot_every_s() >= 1, "replay.snapshot_every_s",
                  c.snapshot_every_s(), "must be 0 (save only at stop) or >= 1 s");
  errors->Require(c.error_buffer() >= 0, "replay.error_buffer", c.error_buffer(), "must be >= 0");
}

double EffectiveSamplesPerInsert(const pb::Config& c) {
  const double spi = c.replay().samples_per_insert();
  if (spi >= 0) return spi;
  const double n = c.env().num_aircraft();
  const double batch =
      c.learner().batch_size() * (c.learner().batch_mode() == pb::JOINT_STEPS ? n : 1.0);
  return batch / (c.learner().update_every_env_steps() * n);
}

}  // namespace skysep::replay
