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
#include "tests/testing/util.h"

namespace {

using skysep::testing::CountLines;

TEST(RuntimeTest, AllInOneTrainingOverDdsLearnsAndStopsCleanly) {
  const auto dir = std::filesystem::temp_directory_path() / ("skysep_runtime_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string domain = std::to_string(skysep::testing::kDomainRuntimeAllInOne);
  // A monitor watching every run on the domain while the run goes on.
  const std::string monitor_csv = (dir / "monitor.csv").string();
  FILE* monitor = popen((std::string(SKYSEP_BINARY) + " monitor --exit-when-done --duration 120 --interval 0.5 --csv " +
                         monitor_csv + " --set transport.domain_id=" + domain + " 2>&1").c_str(),
                        "r");
  ASSERT_NE(monitor, nullptr);
  const std::string cmd =
      std::string(SKYSEP_BINARY) +
      " train --transport dds --actors 2 --run-id rt --episodes 40 --log-level warn"
      " --set env.num_aircraft=6 --set env.episode_steps=40 --set actor.num_envs=2"
      " --set learner.batch_mode=agent_rows --set learner.batch_size=64 --set learner.hidden=32"
      " --set learner.update_every_env_steps=2 --set replay.min_size_transitions=240"
      " --set replay.error_buffer=5000"
      " --set transport.domain_id=" + domain +
      " --set run.out_dir=" + dir.string();
  const skysep::testing::CommandResult r = skysep::testing::RunCommand(cmd);
  const std::string& out = r.output;
  EXPECT_EQ(r.exit_code, 0) << out;
  const auto run = dir / "rt";
  EXPECT_GE(CountLines(run / "episodes.csv"), 1 + 40) << out;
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

  // The monitor saw the run: its rows name run "rt" with learner updates.
  std::string monitor_out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), monitor)) > 0) monitor_out.append(buf.data(), n);
  pclose(monitor);
  std::ifstream mon(monitor_csv);
  bool saw_updates = false;
  while (std::getline(mon, line)) {
    if (line.find(",rt,") == std::string::npos) continue;
    // learner_updates is the 12th column.
    size_t p = 0;
    for (int k = 0; k < 11 && p != std::string::npos; ++k) p = line.find(',', p) + 1;
    saw_updates = saw_updates || std::stol(line.substr(p)) > 0;
  }
  EXPECT_TRUE(saw_updates) << monitor_out;
  std::filesystem::remove_all(dir);
}

}  // namespace
