// The distributed runtime as a user starts it: `skysep train --transport dds` runs the replay
// service, the learner and two actor processes over DDS on loopback, on a test domain.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "tests/integration/test_domains.h"

namespace {

int Lines(const std::filesystem::path& p) {
  std::ifstream in(p);
  int n = 0;
  std::string line;
  while (std::getline(in, line)) ++n;
  return n;
}

TEST(RuntimeTest, AllInOneTrainingOverDdsLearnsAndStopsCleanly) {
  const auto dir = std::filesystem::temp_directory_path() / ("skysep_runtime_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const std::string cmd =
      std::string(SKYSEP_BINARY) +
      " train --transport dds --actors 2 --run-id rt --episodes 8 --log-level warn"
      " --set env.num_aircraft=6 --set env.episode_steps=40 --set actor.num_envs=2"
      " --set learner.batch_mode=agent_rows --set learner.batch_size=64 --set learner.hidden=32"
      " --set learner.update_every_env_steps=2 --set replay.min_size_transitions=240"
      " --set replay.error_buffer=5000"
      " --set transport.domain_id=" + std::to_string(skysep::testing::kDomainRuntimeAllInOne) +
      " --set run.out_dir=" + dir.string() + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  const int status = pclose(pipe);
  ASSERT_TRUE(WIFEXITED(status)) << out;
  EXPECT_EQ(WEXITSTATUS(status), 0) << out;
  const auto run = dir / "rt";
  EXPECT_GE(Lines(run / "episodes.csv"), 1 + 8) << out;
  EXPECT_TRUE(std::filesystem::exists(run / "checkpoint.skyckpt"));
  EXPECT_TRUE(std::filesystem::exists(run / "learning_curves.png"));
  // Updates happened: the last CSV row's `updates` column is positive.
  std::ifstream in(run / "episodes.csv");
  std::string line, last;
  while (std::getline(in, line)) last = line;
  int comma = 0;
  size_t pos = 0;
  while (comma < 4 && (pos = last.find(',', pos)) != std::string::npos) ++comma, ++pos;
  EXPECT_GT(std::stoi(last.substr(pos)), 0) << last;
  std::filesystem::remove_all(dir);
}

}  // namespace
