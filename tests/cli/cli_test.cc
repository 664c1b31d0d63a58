// Runs the real `skysep` binary as a user would.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

namespace {

struct Result {
  int exit_code;
  std::string output;  // stdout and stderr
};

Result RunSkysep(const std::string& args) {
  const std::string cmd = std::string(SKYSEP_BINARY) + " " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  EXPECT_NE(pipe, nullptr);
  Result r{-1, ""};
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TEST(CliTest, HelpListsEverySubcommand) {
  const Result r = RunSkysep("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* sub : {"config", "train", "actor", "replay", "learner", "monitor", "eval",
                          "render", "experiment", "report"}) {
    EXPECT_NE(r.output.find(std::string("\n  ") + sub), std::string::npos) << sub << r.output;
  }
}

TEST(CliTest, VersionNamesTheStack) {
  const Result r = RunSkysep("--version");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("skysep 0.1.0"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("LibTorch 1.13"), std::string::npos) << r.output;
}

TEST(CliTest, ReportOfADirectoryWithoutRunsIsAUsageError) {
  const Result r = RunSkysep("report /tmp --out /tmp/skysep_cli_report_unused");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("'/tmp' holds no run"), std::string::npos) << r.output;
}

TEST(CliTest, ExperimentRefusesAnUnknownMethod) {
  const Result r = RunSkysep("experiment --methods rel-fnn,big-cnn --out /tmp/skysep_cli_exp_unused");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("'big-cnn' is not one of"), std::string::npos) << r.output;
}

TEST(CliTest, ConfigPrintsEffectiveValues) {
  const Result r = RunSkysep("config --set learner.batch_size=512 --set env.profile=atcenv");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("batch_size: 512"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("profile: ATCENV"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("capacity_transitions: 20000000"), std::string::npos) << r.output;
}

TEST(CliTest, BadOverrideExitsWithUsageError) {
  const Result r = RunSkysep("config --set learner.batch_size=abc");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--set learner.batch_size=abc: 'abc' is not a 32-bit integer"),
            std::string::npos)
      << r.output;
}

TEST(CliTest, InvalidValueExitsWithUsageError) {
  const Result r = RunSkysep("config --set learner.batch_size=0");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("learner.batch_size = 0"), std::string::npos) << r.output;
}

TEST(CliTest, NoSubcommandIsAUsageError) {
  const Result r = RunSkysep("");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("subcommand"), std::string::npos) << r.output;
}

}  // namespace
