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

TEST(ValidateConfigTest, OutOfRangeValueNamesFieldValueAndLimit) {
  pb::Config c = DefaultConfig();
  c.mutable_learner()->set_batch_size(0);
  EXPECT_NE(ValidationError(c).find("learner.batch_size = 0: must be in [1, 1048576]"),
            std::string::npos);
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
