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
  errors->Require(c.gamma() > 0 && c.gamma() <= 1, "learner.gamma", c.gamma(), "must be in (0, 1]");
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
  const bool tokens = c.architecture() == pb::ABS_TRANSFORMER ||
                      c.architecture() == pb::REL_TRANSFORMER || c.architecture() == pb::REL_GRU;
  const bool attention = tokens && c.architecture() != pb::REL_GRU;
  const bool atcenv = c.networks() == pb::LearnerConfig::ATCENV;
  errors->Require(c.attention() == pb::LearnerConfig::DOT || (attention && !atcenv),
                  "learner.attention", "additive",
                  "needs a transformer (abs-transformer, rel-transformer) and learner.networks = "
                  "clean (the published code's attention is dot)");
  errors->Require(c.attention_k() >= 0 && c.attention_k() <= 4096, "learner.attention_k",
                  c.attention_k(), "must be in [0, 4096] (0 = every other aircraft)");
  errors->Require(c.attention_k() == 0 || tokens, "learner.attention_k", c.attention_k(),
                  "needs a transformer or rel-gru (FNNs read a fixed number of neighbours "
                  "already: env.num_neighbors)");
  errors->Require(c.networks() != pb::LearnerConfig::ATCENV || c.architecture() != pb::REL_GRU,
                  "learner.networks", "atcenv",
                  "has no rel-gru (the published code has no RNN): use learner.networks = clean");
  errors->Require(c.attention_lr_final_scale() >= 0 && c.attention_lr_final_scale() <= 1,
                  "learner.attention_lr_final_scale", c.attention_lr_final_scale(),
                  "must be in [0, 1] (0 freezes the encoder)");
  errors->Require(c.attention_lr_decay_start_episode() >= 0,
                  "learner.attention_lr_decay_start_episode", c.attention_lr_decay_start_episode(),
                  "must be >= 0");
  errors->Require(c.attention_lr_decay_end_episode() >= c.attention_lr_decay_start_episode(),
                  "learner.attention_lr_decay_end_episode", c.attention_lr_decay_end_episode(),
                  "must be >= learner.attention_lr_decay_start_episode");
  errors->Require(c.attention_lr_final_scale() == 1 || tokens, "learner.attention_lr_final_scale",
                  c.attention_lr_final_scale(),
                  "needs an encoder with weights (a transformer or rel-gru): FNNs have none");
}

double EncoderLrScale(const pb::LearnerConfig& c, int64_t episodes) {
  const double end_scale = c.attention_lr_final_scale();
  if (end_scale == 1 || episodes <= c.attention_lr_decay_start_episode()) return 1;
  if (episodes >= c.attention_lr_decay_end_episode()) return end_scale;
  const double span = static_cast<double>(c.attention_lr_decay_end_episode() -
                                          c.attention_lr_decay_start_episode());
  const double f = static_cast<double>(episodes - c.attention_lr_decay_start_episode()) / span;
  return 1 + f * (end_scale - 1);
}

}  // namespace skysep::learner
