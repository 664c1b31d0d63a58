#include "common/config.h"

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include <google/protobuf/util/message_differencer.h>

#include <gtest/gtest.h>

#include "tests/testing/errors.h"

#include "common/error.h"

namespace skysep {
namespace {

using testing::ErrorOf;

TEST(ConfigTest, DefaultsArePresentAndMatchTheSchema) {
  const pb::Config c = DefaultConfig();
  EXPECT_TRUE(c.learner().has_batch_size());
  EXPECT_EQ(c.learner().batch_size(), 2048);
  EXPECT_EQ(c.replay().capacity_transitions(), 20000000);
  EXPECT_EQ(c.env().num_aircraft(), 20);
  EXPECT_EQ(c.transport().kind(), pb::DDS);
  EXPECT_NE(ConfigToText(c).find("batch_size: 2048"), std::string::npos);
}

TEST(ConfigTest, UnknownFieldNamesFileLineAndColumn) {
  const std::string msg = ErrorOf(
      [] { ParseConfigText("learner {\n  batch_size: 64\n  bogus_field: 3\n}\n", "run.txtpb"); },
      ErrorCode::kParse);
  EXPECT_NE(msg.find("run.txtpb:3:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("bogus_field"), std::string::npos) << msg;
}

TEST(ConfigTest, WrongTypeNamesFileLineAndColumn) {
  const std::string msg =
      ErrorOf([] { ParseConfigText("env {\n  num_aircraft: \"many\"\n}\n", "a.txtpb"); },
              ErrorCode::kParse);
  EXPECT_NE(msg.find("a.txtpb:2:17"), std::string::npos) << msg;
}

TEST(ConfigTest, FileValuesOverrideDefaultsAndKeepTheRest) {
  const pb::Config c = ParseConfigText("learner { batch_size: 64 }", "x");
  EXPECT_EQ(c.learner().batch_size(), 64);
  EXPECT_EQ(c.learner().gamma(), 1.0);
  EXPECT_TRUE(c.env().has_num_aircraft());
}

TEST(ConfigTest, MissingFileIsNotFound) {
  const std::string msg =
      ErrorOf([] { LoadConfigFile("/nonexistent/run.txtpb"); }, ErrorCode::kNotFound);
  EXPECT_NE(msg.find("/nonexistent/run.txtpb"), std::string::npos);
}

TEST(ConfigTest, SetOverridesEachScalarType) {
  pb::Config c = DefaultConfig();
  ApplyOverride(&c, "learner.batch_size=512");
  ApplyOverride(&c, "learner.tau=0.01");
  ApplyOverride(&c, "env.profile=atcenv");
  ApplyOverride(&c, "learner.architecture=rel-transformer");
  ApplyOverride(&c, "run.run_id=abc");
  ApplyOverride(&c, "run.seed=7");
  ApplyOverride(&c, "replay.capacity_transitions=123456789012");
  EXPECT_EQ(c.learner().batch_size(), 512);
  EXPECT_DOUBLE_EQ(c.learner().tau(), 0.01);
  EXPECT_EQ(c.env().profile(), pb::ATCENV);
  EXPECT_EQ(c.learner().architecture(), pb::REL_TRANSFORMER);
  EXPECT_EQ(c.run().run_id(), "abc");
  EXPECT_EQ(c.run().seed(), 7u);
  EXPECT_EQ(c.replay().capacity_transitions(), 123456789012);
}

TEST(ConfigTest, SetRejectsBadInputWithTheReason) {
  pb::Config c = DefaultConfig();
  auto set = [&](const char* a) {
    return ErrorOf([&] { ApplyOverride(&c, a); }, ErrorCode::kInvalidArgument);
  };
  EXPECT_NE(set("learner.batch_size=abc").find("'abc' is not a 32-bit integer"), std::string::npos);
  EXPECT_NE(set("learner.batch_size=99999999999").find("32-bit"), std::string::npos);
  EXPECT_NE(set("learner.tau=nan").find("not a finite number"), std::string::npos);
  EXPECT_NE(set("learner.batchsize=5").find("'learner' has no field 'batchsize'"),
            std::string::npos);
  EXPECT_NE(set("nosuch.x=5").find("the config has no field 'nosuch'"), std::string::npos);
  EXPECT_NE(set("env.profile=bogus").find("is not one of PAPER, ATCENV"), std::string::npos);
  EXPECT_NE(set("learner=5").find("is a section"), std::string::npos);
  EXPECT_NE(set("learner.batch_size.x=5").find("is a value, not a section"), std::string::npos);
  EXPECT_NE(set("learner.batch_size").find("expected section.field=value"), std::string::npos);
  EXPECT_EQ(c.learner().batch_size(), 2048) << "a rejected override must change nothing";
}

TEST(ConfigTest, SavedConfigRoundTrips) {
  pb::Config c = DefaultConfig();
  ApplyOverride(&c, "learner.batch_size=100");
  ApplyOverride(&c, "run.run_id=round-trip");
  const auto path = std::filesystem::temp_directory_path() /
                    ("skysep_config_test_" + std::to_string(::getpid()) + ".txtpb");
  SaveConfig(c, path.string());
  const pb::Config back = LoadConfigFile(path.string());
  std::filesystem::remove(path);
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(c, back));
}

// The run's processes read config.txtpb as their --config while the learner writes it again:
// a reader must see the whole file, old or new, never a truncated one (which parses as the
// defaults: another domain and run id; RuntimeTest.AReplayKilledAfterASnapshotResumesFromIt's
// actor once joined domain 0 so). Writes again and again while another thread reads.
TEST(ConfigTest, AReaderNeverSeesAPartlyWrittenConfig) {
  pb::Config c = DefaultConfig();
  ApplyOverride(&c, "run.run_id=atomic");
  ApplyOverride(&c, "transport.domain_id=121");
  const auto path = std::filesystem::temp_directory_path() /
                    ("skysep_config_atomic_" + std::to_string(::getpid()) + ".txtpb");
  SaveConfig(c, path.string());
  std::atomic<bool> done{false};
  int partial = 0, reads = 0;
  std::thread reader([&] {
    while (!done.load()) {
      const pb::Config got = LoadConfigFile(path.string());
      ++reads;
      if (got.run().run_id() != "atomic" || got.transport().domain_id() != 121) ++partial;
    }
  });
  for (int k = 0; k < 300; ++k) SaveConfig(c, path.string());
  done = true;
  reader.join();
  std::filesystem::remove(path);
  EXPECT_GT(reads, 0);
  EXPECT_EQ(partial, 0) << partial << " of " << reads << " reads saw a partly written file";
}

TEST(ConfigTest, ValidationNamesFieldValueAndLimit) {
  pb::Config c = DefaultConfig();
  c.mutable_runtime()->set_torch_threads(-1);
  c.mutable_transport()->set_domain_id(500);
  ConfigErrors errors;
  ValidateRuntimeConfig(c.runtime(), &errors);
  ValidateTransportConfig(c.transport(), &errors);
  ValidateRunConfig(c.run(), &errors);
  ASSERT_EQ(errors.errors().size(), 2u);
  EXPECT_EQ(errors.errors()[0],
            "runtime.torch_threads = -1: must be in [0, 256] (0 = one per core)");
  EXPECT_EQ(errors.errors()[1], "transport.domain_id = 500: must be in [0, 230], or -1 (auto)");
  const std::string msg = ErrorOf([&] { errors.ThrowIfAny(); }, ErrorCode::kInvalidArgument);
  EXPECT_NE(msg.find("transport.domain_id = 500"), std::string::npos);
}

TEST(ConfigTest, RunIdMustBeAPlainName) {
  pb::Config c = DefaultConfig();
  c.mutable_run()->set_run_id("../etc");
  ConfigErrors errors;
  ValidateRunConfig(c.run(), &errors);
  ASSERT_EQ(errors.errors().size(), 1u);
  EXPECT_NE(errors.errors()[0].find("run.run_id = '../etc'"), std::string::npos);
}

}  // namespace
}  // namespace skysep

namespace skysep {
namespace {

// Every protocol's replay keeps every transition its run makes (the published code's buffer
// never fills): episodes x steps x aircraft agent transitions, and room for the episodes still
// running at the end (at least 2 %).
TEST(ConfigTest, ProtocolReplaysKeepEveryTransitionOfTheRun) {
  for (const char* name : {"reduced", "paper", "fast"}) {
    SCOPED_TRACE(name);
    const pb::Config c =
        LoadConfigFile(std::string(SKYSEP_SOURCE_DIR) + "/deploy/protocols/" + name + ".txtpb");
    const double made =
        static_cast<double>(c.run().episodes()) * c.env().episode_steps() * c.env().num_aircraft();
    EXPECT_GE(static_cast<double>(c.replay().capacity_transitions()), 1.02 * made);
  }
}

// Runs with their own CA get their own domain (1..99, below the tests' 100 and up), the same in
// every process of a run; an explicit domain, a lab CA or security off keep theirs (0 for auto).
TEST(ConfigTest, AutoDomainsKeepRunsWithTheirOwnCaApart) {
  pb::TransportConfig t = DefaultConfig().transport();
  ASSERT_EQ(t.domain_id(), -1);
  std::set<int> seen;
  for (int k = 0; k < 200; ++k) {
    const std::string run = "run-" + std::to_string(k);
    const int d = DomainId(t, run);
    EXPECT_GE(d, 1) << run;
    EXPECT_LE(d, 99) << run;
    EXPECT_EQ(d, DomainId(t, run)) << run;
    seen.insert(d);
  }
  // Spread over the range (a start: `train` then skips a domain held on this machine,
  // dds::FirstFreeDomain, so two runs started here never share one).
  EXPECT_GE(seen.size(), 80u);
  t.set_domain_id(42);
  EXPECT_EQ(DomainId(t, "rel-fnn-s1"), 42);
  t.set_domain_id(-1);
  t.set_security_dir("/lab/ca");
  EXPECT_EQ(DomainId(t, "rel-fnn-s1"), 0);
  t.clear_security_dir();
  t.set_security(pb::OFF);
  EXPECT_EQ(DomainId(t, "rel-fnn-s1"), 0);
}

}  // namespace
}  // namespace skysep
