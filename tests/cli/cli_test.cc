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
  EXPECT_NE(r.output.find("learner precision auto: "), std::string::npos) << r.output;
}

TEST(CliTest, PrecisionIsAConfigField) {
  const CommandResult r = RunSkysep("config --set learner.precision=bf16");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("precision: BF16"), std::string::npos) << r.output;
  const CommandResult bad = RunSkysep("config --set learner.precision=fp16");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("'fp16' is not one of AUTO, FP32, BF16"), std::string::npos) << bad.output;
}

TEST(CliTest, BenchJsonHasUpdatesGemmAndProtocolHours) {
  const CommandResult r = RunSkysep(
      "bench --architectures rel-fnn --batch-mode agent_rows --precision fp32 --iterations 1 --min-seconds 0 "
      "--threads 1 --json --log-level warn");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* key : {"\"updates\": [{\"architecture\": \"rel-fnn\", \"batch_mode\": \"agent_rows\", "
                          "\"precision\": \"fp32\", \"threads\": 1",
                          "\"gemm_gflops\": {\"fp32\": ", "\"protocol_hours\": {\"reduced\": {\"rel-fnn\": ",
                          "\"sim_agent_steps_per_s\": ", "\"actor_step_ms\": {\"rel-fnn\": "}) {
    EXPECT_NE(r.output.find(key), std::string::npos) << key << "\n" << r.output;
  }
  // The paper protocol batches joint steps, which this run did not measure: no estimate.
  EXPECT_NE(r.output.find("\"paper\": {}"), std::string::npos) << r.output;
}

TEST(CliTest, BenchEstimatesAtThePrecisionTheConfigRuns) {
  const CommandResult r = RunSkysep(
      "bench --architectures rel-fnn --batch-mode agent_rows --precision fp32,bf16 --iterations 1 "
      "--min-seconds 0 --threads 1 --json --log-level warn --set learner.precision=fp32");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("\"protocol_precision\": \"fp32\""), std::string::npos) << r.output;
}

TEST(CliTest, BenchRefusesAnUnknownArchitecture) {
  const CommandResult r = RunSkysep("bench --architectures rel-fnn,big-cnn");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("big-cnn"), std::string::npos) << r.output;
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
