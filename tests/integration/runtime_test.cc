// The distributed runtime as a user starts it: `skysep train --transport dds` runs the replay
// service, the learner and two actor processes over DDS on loopback, on a test domain.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/integration/test_domains.h"
#include "tests/testing/util.h"

namespace {

using skysep::testing::CountLines;
using skysep::testing::FindProcess;
using skysep::testing::RunCommand;
using skysep::testing::WaitFor;

// Episodes in episodes.csv reported by actor `id` (its second column).
int EpisodesOfActor(const std::filesystem::path& csv, int id) {
  std::ifstream in(csv);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    const size_t a = line.find(',');
    if (a != std::string::npos &&
        line.substr(a + 1, line.find(',', a + 1) - a - 1) == std::to_string(id))
      ++n;
  }
  return n;
}

TEST(RuntimeTest, AllInOneTrainingOverDdsLearnsAndStopsCleanly) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("skysep_runtime_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string domain = std::to_string(skysep::testing::kDomainRuntimeAllInOne);
  // A monitor watching every run on the domain while the run goes on.
  const std::string monitor_csv = (dir / "monitor.csv").string();
  // With DDS Security (the default) a monitor takes the credentials of the run it watches; the
  // first process of the run makes them, here the monitor.
  FILE* monitor = popen(
      (std::string(SKYSEP_BINARY) +
       " monitor --run rt --exit-when-done --duration 120 --interval 0.5 --csv " + monitor_csv +
       " --set transport.domain_id=" + domain + " --set run.out_dir=" + dir.string() + " 2>&1")
          .c_str(),
      "r");
  ASSERT_NE(monitor, nullptr);
  const std::string cmd =
      std::string(SKYSEP_BINARY) +
      " train --transport dds --actors 2 --run-id rt --episodes 40 --log-level warn"
      " --set env.num_aircraft=6 --set env.episode_steps=40 --set actor.num_envs=2"
      " --set learner.batch_mode=agent_rows --set learner.batch_size=64 --set learner.hidden=32"
      " --set learner.update_every_env_steps=2 --set replay.min_size_transitions=240"
      " --set replay.error_buffer=5000"
      " --set transport.domain_id=" +
      domain + " --set run.out_dir=" + dir.string();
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

// A small all-in-one run, one actor, that goes on until stopped (100000 episodes).
std::string EndlessTrainCommand(const std::string& run_id, int domain,
                                const std::filesystem::path& dir,
                                const std::string& log_level = "warn") {
  return std::string(SKYSEP_BINARY) + " train --transport dds --actors 1 --run-id " + run_id +
         " --episodes 100000 --log-level " + log_level +
         " --set env.num_aircraft=6 --set env.episode_steps=30 --set actor.num_envs=2"
         " --set learner.batch_mode=agent_rows --set learner.batch_size=64 --set learner.hidden=32"
         " --set learner.update_every_env_steps=2 --set replay.min_size_transitions=240"
         " --set transport.domain_id=" +
         std::to_string(domain) + " --set run.out_dir=" + dir.string();
}

// `train --transport dds` watches its processes: a killed actor is replaced by a new one and
// the run goes on; a killed replay service stops the run with an error that names it, and the
// learner still writes its checkpoint.
TEST(RuntimeTest, AllInOneRunReplacesADeadActorAndStopsWhenTheReplayDies) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("skysep_supervision_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const auto run = dir / "sv";
  const std::string cfg = (run / "config.txtpb").string();
  const std::string cmd =
      EndlessTrainCommand("sv", skysep::testing::kDomainRuntimeSupervision, dir);
  skysep::testing::CommandResult r;
  std::thread runner([&] { r = RunCommand(cmd, /*timeout_s=*/150); });

  // Kill actor-0 once it has finished episodes; actor-1 takes its place and reports its own.
  const std::string actor0 = "/proc/self/exe actor --actor-id 0 --config " + cfg;
  const bool actor0_worked =
      WaitFor([&] { return EpisodesOfActor(run / "episodes.csv", 0) >= 2; }, 60);
  const pid_t a0 = FindProcess(actor0);
  if (actor0_worked && a0 > 0) kill(a0, SIGKILL);
  const bool actor1_worked =
      WaitFor([&] { return EpisodesOfActor(run / "episodes.csv", 1) >= 2; }, 60);
  // Then the replay service.
  const pid_t replay = FindProcess("/proc/self/exe replay --config " + cfg);
  if (replay > 0) kill(replay, SIGKILL);
  runner.join();

  EXPECT_TRUE(actor0_worked) << r.output;
  EXPECT_GT(a0, 0) << r.output;
  EXPECT_TRUE(actor1_worked) << r.output;
  EXPECT_GT(replay, 0) << r.output;
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("actor-0 exited before the run ended (signal 9 (Killed)); starting "
                          "actor-1 in its place (restart 1 of 3)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("replay exited before the run ended (signal 9 (Killed))"),
            std::string::npos)
      << r.output;
  EXPECT_TRUE(std::filesystem::exists(run / "checkpoint.skyckpt"));
  EXPECT_EQ(FindProcess("/proc/self/exe", cfg), 0) << "a process of the run outlived it";
  std::filesystem::remove_all(dir);
}

// The processes of an all-in-one run stop with it when `train` itself is killed (no orphans
// waiting forever); the learner still writes its checkpoint and the replay its table.
TEST(RuntimeTest, AllInOneProcessesStopWhenTrainIsKilled) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("skysep_orphans_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const auto run = dir / "or";
  const std::string cfg = (run / "config.txtpb").string();
  const std::string cmd =
      EndlessTrainCommand("or", skysep::testing::kDomainRuntimeOrphans, dir, "info");
  skysep::testing::CommandResult r;
  std::thread runner([&] { r = RunCommand(cmd, /*timeout_s=*/120); });
  const bool worked = WaitFor([&] { return CountLines(run / "episodes.csv") >= 3; }, 60);
  const pid_t train = FindProcess(std::string(SKYSEP_BINARY) + " train", dir.string());
  if (train > 0) kill(train, SIGKILL);
  const bool all_gone = WaitFor([&] { return FindProcess("/proc/self/exe", cfg) == 0; }, 40);
  // Orphans would hold the runner's pipe open forever.
  for (pid_t p; (p = FindProcess("/proc/self/exe", cfg)) != 0;) kill(p, SIGKILL);
  runner.join();
  EXPECT_TRUE(worked) << r.output;
  EXPECT_GT(train, 0);
  EXPECT_TRUE(all_gone) << "processes of the run outlived `train`";
  EXPECT_TRUE(std::filesystem::exists(run / "checkpoint.skyckpt")) << r.output;
  EXPECT_TRUE(std::filesystem::exists(run / "replay_table.skyrt")) << r.output;
  std::filesystem::remove_all(dir);
}

// A SIGTERM to `train` alone (not its process group: a service manager's stop) reaches every
// process of the run through it: the learner checkpoints, the replay saves its table, `train`
// exits 130 and no process outlives it.
TEST(RuntimeTest, AllInOneRunStopsCleanlyOnASignalToTrainAlone) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("skysep_signal_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const auto run = dir / "sg";
  const std::string cfg = (run / "config.txtpb").string();
  const std::string cmd =
      EndlessTrainCommand("sg", skysep::testing::kDomainRuntimeSignal, dir, "info");
  skysep::testing::CommandResult r;
  std::thread runner([&] { r = RunCommand(cmd, /*timeout_s=*/150); });
  const bool worked = WaitFor([&] { return CountLines(run / "episodes.csv") >= 3; }, 90);
  const pid_t train = FindProcess(std::string(SKYSEP_BINARY) + " train", dir.string());
  if (train > 0) kill(train, SIGTERM);
  const bool all_gone = WaitFor([&] { return FindProcess("/proc/self/exe", cfg) == 0; }, 60);
  for (pid_t p; (p = FindProcess("/proc/self/exe", cfg)) != 0;) kill(p, SIGKILL);
  runner.join();
  EXPECT_TRUE(worked) << r.output;
  ASSERT_GT(train, 0);
  EXPECT_TRUE(all_gone) << "processes of the run outlived `train`";
  EXPECT_EQ(r.exit_code, 130) << r.output;
  EXPECT_NE(r.output.find("stop requested: passing it on"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("replay table saved (for a resume)"), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::exists(run / "checkpoint.skyckpt")) << r.output;
  EXPECT_TRUE(std::filesystem::exists(run / "replay_ledger.txtpb")) << r.output;
  EXPECT_TRUE(std::filesystem::exists(run / "actor-0_ledger.txtpb")) << r.output;
  std::filesystem::remove_all(dir);
}

// A run over DDS resumed: the replay restores its table, the episode log goes on without a
// gap; a resume with the log deleted, or with a table older than the checkpoint, is refused
// with a message that says how to go on.
TEST(RuntimeTest, AResumedRunGoesOnAndADamagedOneIsRefused) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("skysep_resume_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const fs::path run = dir / "rs";
  const auto train = [&](int episodes, const std::string& extra) {
    return RunCommand(std::string(SKYSEP_BINARY) + " train --transport dds --actors 1 --run-id rs" +
                          " --episodes " + std::to_string(episodes) + " --log-level warn" + extra +
                          " --set env.num_aircraft=6 --set env.episode_steps=30"
                          " --set actor.num_envs=2 --set learner.batch_mode=agent_rows"
                          " --set learner.batch_size=64 --set learner.hidden=32"
                          " --set learner.update_every_env_steps=2"
                          " --set replay.min_size_transitions=240 --set transport.domain_id=" +
                          std::to_string(skysep::testing::kDomainRuntimeResume) +
                          " --set run.out_dir=" + dir.string(),
                      /*timeout_s=*/120);
  };
  const auto first = train(20, "");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  ASSERT_TRUE(fs::exists(run / "replay_table.skyrt"));
  const auto second = train(40, " --resume");
  ASSERT_EQ(second.exit_code, 0) << second.output;
  EXPECT_EQ(CountLines(run / "episodes.csv"), 1 + 40) << second.output;
  // The first session's ledgers are kept beside the second's.
  int kept = 0;
  for (const auto& e : fs::directory_iterator(run / "ledgers")) {
    kept += e.path().filename().string().rfind("replay_ledger.", 0) == 0 ? 1 : 0;
  }
  EXPECT_EQ(kept, 1);
  EXPECT_TRUE(fs::exists(run / "replay_ledger.txtpb"));
  // Episodes numbered 1..40 without a gap.
  std::ifstream in(run / "episodes.csv");
  std::string line;
  std::getline(in, line);
  for (int k = 1; std::getline(in, line); ++k) ASSERT_EQ(std::stoi(line), k) << line;

  // A table saved before the checkpoint (as if the replay had not saved at the last stop).
  fs::last_write_time(run / "replay_table.skyrt",
                      fs::last_write_time(run / "checkpoint.skyckpt") - std::chrono::hours(1));
  const auto older = train(60, " --resume");
  EXPECT_NE(older.exit_code, 0) << older.output;
  EXPECT_NE(older.output.find("was saved before the checkpoint"), std::string::npos)
      << older.output;
  EXPECT_NE(older.output.find("--accept-older-table"), std::string::npos) << older.output;

  fs::remove(run / "episodes.csv");
  const auto no_log = train(60, " --resume --accept-older-table");
  EXPECT_NE(no_log.exit_code, 0) << no_log.output;
  EXPECT_NE(no_log.output.find("episodes.csv' is missing, but the checkpoint was written after 40 "
                               "episodes"),
            std::string::npos)
      << no_log.output;
  fs::remove_all(dir);
}

// The replay saves its table every replay.snapshot_every_s: killed, it loses at most that
// interval. Its cut-short save (a leftover .tmp) is removed, and the run resumes from the last
// snapshot once the user accepts that it is older than the learner's checkpoint.
TEST(RuntimeTest, AReplayKilledAfterASnapshotResumesFromIt) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() / ("skysep_snapshot_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const fs::path run = dir / "sn";
  const std::string cfg = (run / "config.txtpb").string();
  const auto command = [&](int episodes, const std::string& extra) {
    return std::string(SKYSEP_BINARY) + " train --transport dds --actors 1 --run-id sn" +
           " --episodes " + std::to_string(episodes) + " --log-level info" + extra +
           " --set env.num_aircraft=6 --set env.episode_steps=30 --set actor.num_envs=2"
           " --set learner.batch_mode=agent_rows --set learner.batch_size=64"
           " --set learner.hidden=32 --set learner.update_every_env_steps=2"
           " --set replay.min_size_transitions=240 --set replay.snapshot_every_s=1"
           " --set transport.domain_id=" +
           std::to_string(skysep::testing::kDomainRuntimeSnapshot) +
           " --set run.out_dir=" + dir.string();
  };
  skysep::testing::CommandResult first;
  std::thread runner([&] { first = RunCommand(command(100000, ""), /*timeout_s=*/120); });
  const bool snapshotted = WaitFor(
      [&] {
        return fs::exists(run / "replay_table.skyrt") && CountLines(run / "episodes.csv") > 6;
      },
      90);
  pid_t replay = 0;
  if (snapshotted)
    WaitFor([&] { return (replay = FindProcess("/proc/self/exe replay", cfg)) != 0; }, 10);
  if (replay != 0) kill(replay, SIGKILL);
  runner.join();
  ASSERT_TRUE(snapshotted) << first.output;
  ASSERT_NE(replay, 0) << first.output;
  EXPECT_EQ(first.exit_code, 1) << first.output;  // the replay died: the run failed, said so
  EXPECT_NE(first.output.find("replay table saved (snapshot)"), std::string::npos) << first.output;
  ASSERT_TRUE(fs::exists(run / "checkpoint.skyckpt")) << first.output;
  { std::ofstream(run / "replay_table.skyrt.tmp") << "a save cut short"; }
  const int done = CountLines(run / "episodes.csv") - 1;
  const auto second = RunCommand(command(done + 10, " --resume --accept-older-table"), 120);
  EXPECT_EQ(second.exit_code, 0) << second.output;
  EXPECT_NE(second.output.find("the remains of a save that was cut short"), std::string::npos)
      << second.output;
  EXPECT_NE(second.output.find("replay table restored"), std::string::npos) << second.output;
  EXPECT_FALSE(fs::exists(run / "replay_table.skyrt.tmp"));
  EXPECT_EQ(CountLines(run / "episodes.csv"), 1 + done + 10) << second.output;
  fs::remove_all(dir);
}

// A process whose peers never come says so (a stalled start is visible in its log).
TEST(RuntimeTest, ALoneActorSaysWhatItWaitsFor) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("skysep_alone_" + std::to_string(::getpid()));
  const auto r = RunCommand(
      std::string(SKYSEP_BINARY) + " actor --set transport.domain_id=" +
          std::to_string(skysep::testing::kDomainRuntimeAlone) +
          " --set run.out_dir=" + dir.string(),
      /*timeout_s=*/20,  // the warning comes 10 s after start-up, later on a loaded machine
      /*whole_group=*/false);
  EXPECT_EQ(r.exit_code, 124) << r.output;  // stopped by the timeout's SIGINT
  EXPECT_NE(r.output.find("actor-0: no weights from the learner after 10 s; is it running for run "
                          "'run' on DDS domain " +
                          std::to_string(skysep::testing::kDomainRuntimeAlone)),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("actor-0 stopped: 0 env steps"), std::string::npos) << r.output;
  std::filesystem::remove_all(dir);
}

// A domain another local user blocks by binding its ports: the run fails at once, says which
// ports are taken and what to do, and does not blame the replay table.
TEST(RuntimeTest, ABlockedDomainIsReportedAsSuch) {
  const int domain = skysep::testing::kDomainRuntimeBlocked;
  const int first = 7400 + 250 * domain + 10;
  const std::vector<int> fds = skysep::testing::BindUdpPorts(first, 130);
  const auto dir =
      std::filesystem::temp_directory_path() / ("skysep_blocked_" + std::to_string(::getpid()));
  const auto r = RunCommand(std::string(SKYSEP_BINARY) + " train --transport dds --episodes 2" +
                                " --set transport.domain_id=" + std::to_string(domain) +
                                " --set run.out_dir=" + dir.string(),
                            /*timeout_s=*/60);
  for (int fd : fds) close(fd);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("UDP ports " + std::to_string(first) + "-" + std::to_string(first + 129) +
                          " (participant indices 0-64 of domain " + std::to_string(domain)),
            std::string::npos)
      << r.output;
  // Whichever process the supervisor sees end first is named, with its status.
  EXPECT_NE(r.output.find("run 'run' failed: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("exited before the run ended (exit status 1"), std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("is not this run's latest"), std::string::npos) << r.output;
  std::filesystem::remove_all(dir);
}

}  // namespace
