#include "cli/validate.h"

#include <gtest/gtest.h>

#include "common/error.h"

namespace skysep::cli {
namespace {

std::string ValidationError(const pb::Config& c) {
  try {
    ValidateConfig(c);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    return e.what();
  }
  return "";
}

TEST(ValidateConfigTest, DefaultsValidate) { EXPECT_NO_THROW(ValidateConfig(DefaultConfig())); }

// A config file can write nan and inf (protobuf text format); --set cannot.
TEST(ValidateConfigTest, NonFiniteNumbersFromAFileAreRefusedByName) {
  const pb::Config c = ParseConfigText(
      "learner { target_entropy: nan }\nenv { max_speed_mps: inf drift_weight: -inf }", "x.txtpb");
  const std::string msg = ValidationError(c);
  EXPECT_NE(msg.find("learner.target_entropy = nan: must be a finite number"), std::string::npos)
      << msg;
  EXPECT_NE(msg.find("env.max_speed_mps = inf: must be a finite number"), std::string::npos) << msg;
  EXPECT_NE(msg.find("env.drift_weight = -inf: must be a finite number"), std::string::npos) << msg;
  EXPECT_NO_THROW(ValidateConfig(ParseConfigText("learner { target_entropy: -3 }", "y.txtpb")));
}

TEST(ValidateConfigTest, SnapshotIntervalIsZeroOrAtLeastASecond) {
  pb::Config c = DefaultConfig();
  c.mutable_replay()->set_snapshot_every_s(0.5);
  EXPECT_NE(ValidationError(c).find("replay.snapshot_every_s = 0.5: must be 0 (save only at stop) "
                                    "or >= 1 s"),
            std::string::npos);
  c.mutable_replay()->set_snapshot_every_s(0);
  EXPECT_NO_THROW(ValidateConfig(c));
}

TEST(ValidateConfigTest, AttentionVariantsNeedANetworkThatHasThem) {
  pb::Config c = DefaultConfig();  // rel-fnn
  c.mutable_learner()->set_attention(pb::LearnerConfig::ADDITIVE);
  EXPECT_NE(ValidationError(c).find("learner.attention = additive: needs a transformer"),
            std::string::npos)
      << ValidationError(c);
  c.mutable_learner()->set_architecture(pb::REL_TRANSFORMER);
  EXPECT_NO_THROW(ValidateConfig(c));
  c.mutable_learner()->set_networks(pb::LearnerConfig::ATCENV);
  EXPECT_NE(ValidationError(c).find("learner.attention = additive"), std::string::npos);
  c.mutable_learner()->set_attention(pb::LearnerConfig::DOT);
  c.mutable_learner()->set_attention_k(16);  // either network set
  EXPECT_NO_THROW(ValidateConfig(c));
  c.mutable_learner()->set_architecture(pb::REL_FNN);
  EXPECT_NE(ValidationError(c).find("learner.attention_k = 16: needs a transformer or rel-gru"),
            std::string::npos)
      << ValidationError(c);
  c.mutable_learner()->set_architecture(pb::REL_TRANSFORMER);
  c.mutable_learner()->set_networks(pb::LearnerConfig::CLEAN);
  EXPECT_NO_THROW(ValidateConfig(c));
  c.mutable_learner()->set_attention_k(-1);
  EXPECT_NE(ValidationError(c).find("learner.attention_k = -1: must be in [0, 4096]"),
            std::string::npos);
  c.mutable_learner()->set_attention_k(0);
  c.mutable_learner()->set_architecture(pb::REL_GRU);
  c.mutable_learner()->set_networks(pb::LearnerConfig::ATCENV);
  EXPECT_NE(ValidationError(c).find("learner.networks = atcenv: has no rel-gru"),
            std::string::npos);
}

TEST(ValidateConfigTest, AttentionScheduleIsOrderedAndNeedsAnEncoder) {
  pb::Config c = DefaultConfig();
  c.mutable_learner()->set_attention_lr_final_scale(0.1);
  EXPECT_NE(ValidationError(c).find("learner.attention_lr_final_scale = 0.1: needs an encoder with "
                                    "weights"),
            std::string::npos);
  c.mutable_learner()->set_architecture(pb::REL_GRU);
  c.mutable_learner()->set_attention_lr_decay_start_episode(500);
  c.mutable_learner()->set_attention_lr_decay_end_episode(100);
  EXPECT_NE(ValidationError(c).find("learner.attention_lr_decay_end_episode = 100: must be >= "
                                    "learner.attention_lr_decay_start_episode"),
            std::string::npos);
  c.mutable_learner()->set_attention_lr_decay_end_episode(900);
  EXPECT_NO_THROW(ValidateConfig(c));
  c.mutable_learner()->set_attention_lr_final_scale(1.5);
  EXPECT_NE(ValidationError(c).find("learner.attention_lr_final_scale = 1.5: must be in [0, 1]"),
            std::string::npos);
}

TEST(ValidateConfigTest, OutOfRangeValueNamesFieldValueAndLimit) {
  pb::Config c = DefaultConfig();
  c.mutable_learner()->set_batch_size(0);
  EXPECT_NE(ValidationError(c).find("learner.batch_size = 0: must be in [1, 1048576]"),
            std::string::npos);
}

TEST(ValidateConfigTest, BankLimitIsOffOrAnAngle) {
  pb::Config c = DefaultConfig();
  c.mutable_env()->set_max_bank_deg(90);
  EXPECT_NE(ValidationError(c).find("env.max_bank_deg = 90: must be in [0, 80]"),
            std::string::npos);
  c.mutable_env()->set_max_bank_deg(-1);
  EXPECT_NE(ValidationError(c).find("env.max_bank_deg = -1"), std::string::npos);
  c.mutable_env()->set_max_bank_deg(25);
  EXPECT_NO_THROW(ValidateConfig(c));
}

TEST(ValidateConfigTest, KeptActorsAreOffOrAPositiveInterval) {
  pb::Config c = DefaultConfig();
  c.mutable_run()->set_keep_actor_every_episodes(-5);
  EXPECT_NE(ValidationError(c).find("run.keep_actor_every_episodes = -5: must be in [0, "),
            std::string::npos);
  c.mutable_run()->set_keep_actor_every_episodes(500);
  EXPECT_NO_THROW(ValidateConfig(c));
}

// The data-parallel learner's and the value SAC's fields, each refused by name.
TEST(ValidateConfigTest, TheTrainingShieldNeedsAHorizonAndAnMvp) {
  pb::Config c = DefaultConfig();
  c.mutable_actor()->set_shield_horizon_s(120);
  EXPECT_EQ(ValidationError(c), "");
  c.mutable_actor()->set_shield_horizon_s(4000);
  EXPECT_NE(ValidationError(c).find("actor.shield_horizon_s = 4000: must be in [0, 3600] seconds"),
            std::string::npos);
  c.mutable_actor()->set_shield_horizon_s(-1);
  EXPECT_NE(ValidationError(c).find("actor.shield_horizon_s = -1"), std::string::npos);
  c.mutable_actor()->set_shield_horizon_s(120);
  for (const char* bad : {"no-drift", "mvp:bluesky", "mvp:-5"}) {
    c.mutable_actor()->set_shield_mvp(bad);
    EXPECT_NE(ValidationError(c).find(std::string("actor.shield_mvp = '") + bad + "'"),
              std::string::npos)
        << bad;
  }
  c.mutable_actor()->set_shield_mvp("mvp:600:1.2");
  EXPECT_EQ(ValidationError(c), "");
}

TEST(ValidateConfigTest, LearnerGroupFieldsNameFieldValueAndLimit) {
  const auto refused = [](const std::string& text, const std::string& expected) {
    const std::string msg = ValidationError(ParseConfigText(text, "x.txtpb"));
    EXPECT_NE(msg.find(expected), std::string::npos) << text << "\n" << msg;
  };
  refused("learner { num_learners: 0 }", "learner.num_learners = 0: must be in [1, 64]");
  refused("learner { num_learners: 65 }", "learner.num_learners = 65: must be in [1, 64]");
  refused("learner { num_learners: 4 batch_size: 3 }",
          "learner.num_learners = 4: must be <= learner.batch_size");
  refused("learner { rendezvous_host: \"\" }",
          "learner.rendezvous_host = : must name rank 0's address");
  refused("learner { rendezvous_port: 70000 }",
          "learner.rendezvous_port = 70000: must be in [0, 65535]");
  refused("learner { collective_timeout_s: 0.5 }",
          "learner.collective_timeout_s = 0.5: must be in [1, 86400]");
  refused("learner { checksum_every_updates: 0 }",
          "learner.checksum_every_updates = 0: must be >= 1");
  refused("learner { critic_v_lr: 0 }", "learner.critic_v_lr = 0: must be in (0, 1)");
  EXPECT_NO_THROW(ValidateConfig(ParseConfigText(
      "learner { num_learners: 2 rendezvous_port: 29500 algorithm: SAC_VALUE }", "y.txtpb")));
}

TEST(ValidateConfigTest, InconsistentPairNamesBothFields) {
  pb::Config c = DefaultConfig();
  c.mutable_replay()->set_capacity_transitions(1000);
  c.mutable_replay()->set_min_size_transitions(1000);
  const std::string msg = ValidationError(c);
  EXPECT_NE(msg.find("replay.capacity_transitions = 1000: must be >= learner.batch_size (2048) "
                     "x 20 agent transitions = 40960"),
            std::string::npos)
      << msg;
}

TEST(ValidateConfigTest, AgentRowBatchesNeedFewerTransitions) {
  pb::Config c = DefaultConfig();
  c.mutable_learner()->set_batch_mode(pb::AGENT_ROWS);
  c.mutable_replay()->set_capacity_transitions(4096);
  c.mutable_replay()->set_min_size_transitions(2048);
  EXPECT_NO_THROW(ValidateConfig(c));
}

TEST(ValidateConfigTest, SpeedBoundsMustBeOrdered) {
  pb::Config c = DefaultConfig();
  c.mutable_env()->set_min_speed_mps(300);
  EXPECT_NE(ValidationError(c).find("env.max_speed_mps = 250: must be >= env.min_speed_mps (300)"),
            std::string::npos);
}

TEST(ValidateConfigTest, EveryViolationIsReportedAtOnce) {
  pb::Config c = DefaultConfig();
  c.mutable_env()->set_num_aircraft(0);
  c.mutable_learner()->set_gamma(2);
  const std::string msg = ValidationError(c);
  EXPECT_NE(msg.find("env.num_aircraft = 0"), std::string::npos);
  EXPECT_NE(msg.find("learner.gamma = 2"), std::string::npos);
}

TEST(ValidateConfigTest, RateLimitWindowMustHoldABatch) {
  pb::Config c = DefaultConfig();
  c.mutable_replay()->set_samples_per_insert(0.5);
  c.mutable_replay()->set_error_buffer(1000);
  EXPECT_NE(ValidationError(c).find("replay.error_buffer = 1000: must be >= 40960"),
            std::string::npos);
}

TEST(ValidateConfigTest, BuildConfigAppliesOverridesInOrder) {
  const pb::Config c = BuildConfig("", {"learner.batch_size=10", "learner.batch_size=20"});
  EXPECT_EQ(c.learner().batch_size(), 20);
}

}  // namespace
}  // namespace skysep::cli
