#include "actor/actor_config.h"

#include <string>

#include "common/error.h"
#include "common/sim/reference_policies.h"

namespace skysep::actor {

void ValidateActorConfig(const pb::ActorConfig& c, ConfigErrors* errors) {
  errors->Require(c.num_envs() >= 1 && c.num_envs() <= 4096, "actor.num_envs", c.num_envs(),
                  "must be in [1, 4096]");
  errors->Require(c.trajectory_every_episodes() >= 0 && c.trajectory_every_episodes() <= 1000000,
                  "actor.trajectory_every_episodes", c.trajectory_every_episodes(),
                  "must be in [0, 1000000] (0 = never)");
  errors->Require(c.shield_horizon_s() >= 0 && c.shield_horizon_s() <= 3600,
                  "actor.shield_horizon_s", c.shield_horizon_s(),
                  "must be in [0, 3600] seconds (0 = no shield)");
  std::string why = "must be an MVP name: mvp, mvp:SECONDS or mvp:SECONDS:MARGIN";
  bool ok = false;
  try {
    ok = c.shield_mvp().rfind("mvp:bluesky", 0) != 0 && sim::ParseMvpName(c.shield_mvp());
  } catch (const Error& e) {
    why = e.what();
  }
  errors->Require(ok, "actor.shield_mvp", "'" + c.shield_mvp() + "'", why);
}

}  // namespace skysep::actor
