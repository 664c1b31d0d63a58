#include "learner/learner_config.h"

namespace skysep::learner {

void ValidateLearnerConfig(const pb::LearnerConfig& c, ConfigErrors* errors) {
  errors->Require(c.batch_size() >= 1 && c.batch_size() <= 1 << 20, "learner.batch_size",
                  c.batch_size(), "must be in [1, 1048576]");
  errors->Require(c.actor_lr() > 0 && c.actor_lr() < 1, "learner.actor_lr", c.actor_lr(),
                  "must be in (0, 1)");
  errors->Require(c.critic_lr() > 0 && c.critic_lr() < 1, "learner.critic_lr", c.critic_lr(),
                  "must be in (0, 1)");
  errors->Require(c.alpha_lr() > 0 && c.alpha_lr() < 1, "learner.alpha_lr", c.alpha_lr(),
                  "must be in (0, 1)");
  errors->Require(c.gamma() > 0 && c.gamma() <= 1, "learner.gamma", c.gamma(),
                  "must be in (0, 1]");
  errors->Require(c.tau() > 0 && c.tau() <= 1, "learner.tau", c.tau(), "must be in (0, 1]");
  errors->Require(c.update_every_env_steps() >= 1, "learner.update_every_env_steps",
                  c.update_every_env_steps(), "must be >= 1");
  errors->Require(c.publish_every_updates() >= 1, "learner.publish_every_updates",
                  c.publish_every_updates(), "must be >= 1");
  errors->Require(c.checkpoint_every_updates() >= 1, "learner.checkpoint_every_updates",
                  c.checkpoint_every_updates(), "must be >= 1");
  errors->Require(c.hidden() >= 1 && c.hidden() <= 8192, "learner.hidden", c.hidden(),
                  "must be in [1, 8192]");
}

}  // namespace skysep::learner
