#include "actor/actor_config.h"

namespace skysep::actor {

void ValidateActorConfig(const pb::ActorConfig& c, ConfigErrors* errors) {
  errors->Require(c.num_envs() >= 1 && c.num_envs() <= 4096, "actor.num_envs", c.num_envs(),
                  "must be in [1, 4096]");
  errors->Require(c.trajectory_every_episodes() >= 0 && c.trajectory_every_episodes() <= 1000000,
                  "actor.trajectory_every_episodes", c.trajectory_every_episodes(),
                  "must be in [0, 1000000] (0 = never)");
}

}  // namespace skysep::actor
