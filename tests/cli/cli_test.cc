// Runs the real `skysep` binary as a user would.
#include <string>

#include <gtest/gtest.h>

#include "tests/testing/util.h"

namespace {

using skysep::testing::CommandResult;

CommandResult RunSkysep(const std::string& args) {
  return skysep::testing::RunCommand(std::string(SKYSEP_BINARY) + " " + args);
}

TEST(CliTest, HelpListsEverySubcommand) {
  const CommandResult r = RunSkysep("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* sub : {"config", "train", "actor", "replay", "learner", "monitor", "eval",
                          "render", "experiment", "report"}) {
    EXPECT_NE(r.output.find(std::string("\n  ") + sub), std::string::npos) << sub << r.output;
  }
}

TEST(CliTest, VersionNamesTheStack) {
  const CommandResult r = RunSkysep("--version");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("skysep 0.1.0"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("LibTorch 1.13"), std::string::npos) << r.output;
}

TEST(CliTest, ReportOfADirectoryWithoutRunsIsAUsageError) {
  const CommandResult r = RunSkysep("report /tmp --out /tmp/skysep_cli_report_unused");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("'/tmp' holds no run"), std::string::npos) << r.output;
}

TEST(CliTest, ExperimentRefusesAnUnknownMethod) {
  const CommandResult r = RunSkysep("experiment --methods rel-fnn,big-cnn --out /tmp/skysep_cli_exp_unused");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("'big-cnn' is not one of"), std::string::npos) << r.output;
}

TEST(CliTest, ConfigPrintsEffectiveValues) {
  const CommandResult r = RunSkysep("config --set learner.batch_size=512 --set env.profile=atcenv");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("batch_size: 512"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("profile: ATCENV"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("capacity_transitions: 20000000"), std::string::npos) << r.output;
}

TEST(CliTest, BadOverrideExitsWithUsageError) {
  const CommandResult r = RunSkysep("config --set learner.batch_size=abc");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--set learner.batch_size=abc: 'abc' is not a 32-bit integer"),
            std::string::npos)
      << r.output;
}

TEST(CliTest, InvalidValueExitsWithUsageError) {
  const CommandResult r = RunSkysep("config --set learner.batch_size=0");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("learner.batch_size = 0"), std::string::npos) << r.output;
}

TEST(CliTest, NoSubcommandIsAUsageError) {
  const CommandResult r = RunSkysep("");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("subcommand"), std::string::npos) << r.output;
}

}  // namespace
