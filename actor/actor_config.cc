#include "actor/actor_config.h"

namespace skysep::actor {

void ValidateActorConfig(const pb::ActorConfig& c, ConfigErrors* errors) {
  errors->Require(c.num_envs() >= 1 && c.num_envs() <= 4096, "actor.num_envs", c.num_envs(),
                  "must be in [1, 4096]");
}

}  // namespace skysep::actor
