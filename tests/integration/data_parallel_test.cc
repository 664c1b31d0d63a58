// Data-parallel learners as a user starts them: `skysep train --transport dds --learners 2`
// on loopback, on test domains (each its own rendezvous port).
#include <signal.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>

#include "proto/status.pb.h"
#include "tests/integration/test_domains.h"
#include "tests/testing/util.h"

namespace {

namespace fs = std::filesystem;
using skysep::testing::CountLines;
using skysep::testing::FindProcess;
using skysep::testing::RunCommand;
using skysep::testing::WaitFor;

std::string TrainCommand(const std::string& run_id, int domain, const fs::path& dir, int episodes,
                         const std::string& extra = "") {
  return std::string(SKYSEP_BINARY) + " train --transport dds --run-id " + run_id + " --episodes " +
         std::to_string(episodes) + " --log-level info" +
         " --set env.num_aircraft=6 --set env.episode_steps=30 --set actor.num_envs=2"
         " --set learner.batch_mode=agent_rows --set learner.batch_size=64 --set learner.hidden=32"
         " --set learner.update_every_env_steps=2 --set learner.checksum_every_updates=20"
         " --set replay.min_size_transitions=240 --set replay.error_buffer=5000"
         " --set transport.domain_id=" +
         std::to_string(domain) + " --set run.out_dir=" + dir.string() + " " + extra;
}

template <class M>
M ReadText(const fs::path& p) {
  M m;
  EXPECT_TRUE(google::protobuf::TextFormat::ParseFromString(skysep::testing::ReadFile(p), &m)) << p;
  return m;
}

// The episode column of episodes.csv, row by row.
std::vector<int> EpisodeNumbers(const fs::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  std::vector<int> out;
  while (std::getline(in, line)) out.push_back(std::stoi(line.substr(0, line.find(','))));
  return out;
}

void ExpectContinuous(const std::vector<int>& episodes, int n) {
  ASSERT_EQ(static_cast<int>(episodes.size()), n);
  for (int k = 0; k < n; ++k) ASSERT_EQ(episodes[static_cast<size_t>(k)], k + 1) << "row " << k;
}

// Two learner ranks and two actors finish the run: every record an actor sent is stored once,
// the episode log runs 1..N; the run resumed with one learner goes on from the same checkpoint.
TEST(DataParallelRunTest, TwoLearnersAndTwoActorsFinishLosingNothingAndResumeWithOne) {
  const fs::path dir = fs::temp_directory_path() / ("skysep_dp_run_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const int domain = skysep::testing::kDomainRuntimeTwoLearners;
  // A monitor shows every rank (it makes the run's credentials, being first).
  FILE* monitor = popen((std::string(SKYSEP_BINARY) +
                         " monitor --run dp --exit-when-done --duration 200 "
                         "--interval 0.5 --set transport.domain_id=" +
                         std::to_string(domain) + " --set run.out_dir=" + dir.string() + " 2>&1")
                            .c_str(),
                        "r");
  ASSERT_NE(monitor, nullptr);
  const auto r = RunCommand(TrainCommand("dp", domain, dir, 30, "--learners 2 --actors 2"), 240);
  std::string monitor_out;
  std::array<char, 4096> buf;
  for (size_t n; (n = fread(buf.data(), 1, buf.size(), monitor)) > 0;)
    monitor_out.append(buf.data(), n);
  pclose(monitor);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(monitor_out.find("learner rank 0: in collectives"), std::string::npos) << monitor_out;
  EXPECT_NE(monitor_out.find("learner rank 1: "), std::string::npos) << monitor_out;
  const fs::path run = dir / "dp";
  EXPECT_NE(r.output.find("started replay, 2 learner ranks and 2 actor(s)"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("learner rank 1/2: the group is complete"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("the learner group stops: rank 0 logged the run's episodes"),
            std::string::npos)
      << r.output;
  ExpectContinuous(EpisodeNumbers(run / "episodes.csv"), 30);
  const auto ledger = ReadText<skysep::pb::ReplayLedger>(run / "replay_ledger.txtpb");
  for (int a = 0; a < 2; ++a) {
    const auto actor =
        ReadText<skysep::pb::ActorLedger>(run / ("actor-" + std::to_string(a) + "_ledger.txtpb"));
    const skysep::pb::SenderLedger* got = nullptr;
    for (const auto& s : ledger.senders()) {
      if (s.sender() == "actor-" + std::to_string(a)) got = &s;
    }
    ASSERT_NE(got, nullptr) << ledger.DebugString();
    EXPECT_GT(actor.records(), 0);
    EXPECT_EQ(got->records(), actor.records()) << ledger.DebugString() << actor.DebugString();
    EXPECT_EQ(got->gaps(), 0);
    EXPECT_EQ(got->duplicates(), 0);
    EXPECT_EQ(got->rejected_records(), 0);
  }
  EXPECT_EQ(ledger.dropped_messages(), 0);

  // The same checkpoint, one learner: the log goes on from episode 31.
  const auto again =
      RunCommand(TrainCommand("dp", domain, dir, 45, "--resume --learners 1 --actors 1"), 240);
  ASSERT_EQ(again.exit_code, 0) << again.output;
  ExpectContinuous(EpisodeNumbers(run / "episodes.csv"), 45);
  fs::remove_all(dir);
}

// SIGKILL of learner rank 1 mid-run: rank 0 writes a checkpoint and the run ends with an exit
// that names rank 1; no process of the run is left waiting.
TEST(DataParallelRunTest, KillingLearnerRank1EndsTheRunWithACheckpointAndNamesIt) {
  const fs::path dir = fs::temp_directory_path() / ("skysep_dp_kill_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const fs::path run = dir / "dk";
  const std::string cfg = (run / "config.txtpb").string();
  const std::string cmd = TrainCommand("dk", skysep::testing::kDomainRuntimeLearnerKilled, dir,
                                       100000, "--learners 2 --actors 1");
  skysep::testing::CommandResult r;
  std::thread runner([&] { r = RunCommand(cmd, /*timeout_s=*/150); });
  const bool worked = WaitFor([&] { return CountLines(run / "episodes.csv") >= 4; }, 90);
  const pid_t rank1 = FindProcess("/proc/self/exe learner --rank 1 --config " + cfg);
  if (worked && rank1 > 0) kill(rank1, SIGKILL);
  const bool all_gone = WaitFor([&] { return FindProcess("/proc/self/exe", cfg) == 0; }, 60);
  for (pid_t p; (p = FindProcess("/proc/self/exe", cfg)) != 0;) kill(p, SIGKILL);
  runner.join();
  ASSERT_TRUE(worked) << r.output;
  ASSERT_GT(rank1, 0) << r.output;
  EXPECT_TRUE(all_gone) << "processes of the run outlived it\n" << r.output;
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("learner rank 1 exited before the run ended (signal 9 (Killed))"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("the learner group lost rank 1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("checkpoint written at update"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(run / "checkpoint.skyckpt")) << r.output;
  fs::remove_all(dir);
}

}  // namespace
