#include "learner/learner_config.h"

namespace skysep::learner {

void ValidateLearnerConfig(const pb::LearnerConfig& c, ConfigErrors* errors) {
  errors->Require(c.batch_size() >= 1 && c.batch_size() <= 1 << 20, "learner.batch_size",
                  c.batch_size(), "must be in [1, 1048576]");
  errors->Require(c.actor_lr() > 0 && c.actor_lr() < 1, "learner.actor_lr", c.actor_lr(),
                  "must be in (0, 1)");
  errors->Require(c.critic_lr() > 0 && c.critic_lr() < 1, "learner.critic_lr", c.critic_lr(),
                  "must be in (0, 1)");
  errors->Require(c.critic_v_lr() > 0 && c.critic_v_lr() < 1, "learner.critic_v_lr",
                  c.critic_v_lr(), "must be in (0, 1)");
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
  errors->Require(c.num_learners() >= 1 && c.num_learners() <= 64, "learner.num_learners",
                  c.num_learners(), "must be in [1, 64]");
  errors->Require(c.num_learners() <= c.batch_size(), "learner.num_learners", c.num_learners(),
                  "must be <= learner.batch_size (every rank samples at least one)");
  errors->Require(!c.rendezvous_host().empty(), "learner.rendezvous_host", c.rendezvous_host(),
                  "must name rank 0's address");
  errors->Require(c.rendezvous_port() >= 0 && c.rendezvous_port() <= 65535,
                  "learner.rendezvous_port", c.rendezvous_port(), "must be in [0, 65535]");
  errors->Require(c.collective_timeout_s() >= 1 && c.collective_timeout_s() <= 86400,
                  "learner.collective_timeout_s", c.collective_timeout_s(),
                  "must be in [1, 86400]");
  errors->Require(c.checksum_every_updates() >= 1, "learner.checksum_every_updates",
                  c.checksum_every_updates(), "must be >= 1");
}

}  // namespace skysep::learner
