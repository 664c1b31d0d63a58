#include "replay/replay_config.h"

namespace skysep::replay {

void ValidateReplayConfig(const pb::ReplayConfig& c, ConfigErrors* errors) {
  errors->Require(c.capacity_transitions() >= 1 && c.capacity_transitions() <= 2000000000,
                  "replay.capacity_transitions", c.capacity_transitions(),
                  "must be in [1, 2e9]");
  errors->Require(c.min_size_transitions() >= 1, "replay.min_size_transitions",
                  c.min_size_transitions(), "must be >= 1");
  errors->Require(c.min_size_transitions() <= c.capacity_transitions(),
                  "replay.min_size_transitions", c.min_size_transitions(),
                  fmt::format("must be <= replay.capacity_transitions ({})",
                              c.capacity_transitions()));
  errors->Require(c.samples_per_insert() >= 0, "replay.samples_per_insert",
                  c.samples_per_insert(), "must be >= 0 (0 = unthrottled)");
  errors->Require(c.error_buffer() >= 0, "replay.error_buffer", c.error_buffer(),
                  "must be >= 0");
}

}  // namespace skysep::replay
