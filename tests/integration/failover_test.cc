// The runtime survives a dying actor: replay, learner and two actors run as separate processes;
// one actor is killed with SIGKILL mid-run, a new one joins and must act with the learner's
// current weights at once; at the end every step record the surviving actors sent is in the
// replay exactly once (the ledgers each process writes are compared).
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>

#include "proto/status.pb.h"
#include "tests/integration/test_domains.h"
#include "tests/testing/util.h"

extern char** environ;

namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

// `skysep <args>` with stdout and stderr to `log`.
pid_t Start(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> all = {SKYSEP_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

using skysep::testing::CountLines;
using skysep::testing::ReadFile;

template <class M>
M ReadText(const fs::path& p) {
  M m;
  EXPECT_TRUE(google::protobuf::TextFormat::ParseFromString(ReadFile(p), &m)) << p;
  return m;
}

// Rows of the learner's episode log (columns episode,actor,...) that come from `actor`.
int EpisodesOf(const fs::path& csv, int actor) {
  std::ifstream in(csv);
  std::string line;
  int n = 0;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    const size_t a = line.find(',');
    if (a != std::string::npos && std::atoi(line.c_str() + a + 1) == actor) ++n;
  }
  return n;
}

// Waits for `pid` up to `timeout`; its exit status, or -1 (then it is killed).
int WaitExit(pid_t pid, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int st = 0;
  while (waitpid(pid, &st, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &st, 0);
      return -1;
    }
    std::this_thread::sleep_for(50ms);
  }
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

const skysep::pb::SenderLedger* Find(const skysep::pb::ReplayLedger& l, const std::string& who) {
  for (const auto& s : l.senders()) {
    if (s.sender() == who) return &s;
  }
  return nullptr;
}

TEST(FailoverTest, KilledActorLosesNothingAndANewActorGetsCurrentWeights) {
  const fs::path dir =
      fs::temp_directory_path() / ("skysep_failover_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  // Flag and value pairs, kept as laid out.
  // clang-format off
  const std::vector<std::string> config = {
      "--log-level", "info",
      "--set", "run.run_id=fo", "--set", "run.out_dir=" + dir.string(),
      "--set", "run.episodes=150",
      "--set", "transport.domain_id=" + std::to_string(skysep::testing::kDomainRuntimeFailover),
      "--set", "env.num_aircraft=6", "--set", "env.episode_steps=40", "--set", "actor.num_envs=2",
      "--set", "learner.batch_mode=agent_rows", "--set", "learner.batch_size=64",
      "--set", "learner.hidden=32", "--set", "learner.update_every_env_steps=1",
      "--set", "replay.min_size_transitions=240", "--set", "replay.error_buffer=2000"};
  // clang-format on
  const auto with = [&](std::vector<std::string> head) {
    head.insert(head.end(), config.begin(), config.end());
    return head;
  };
  const pid_t replay = Start(with({"replay"}), dir / "replay.log");
  const pid_t learner = Start(with({"learner"}), dir / "learner.log");
  const pid_t actor0 = Start(with({"actor", "--actor-id", "0"}), dir / "actor0.log");
  const pid_t actor1 = Start(with({"actor", "--actor-id", "1"}), dir / "actor1.log");
  ASSERT_GT(replay, 0);
  ASSERT_GT(learner, 0);
  ASSERT_GT(actor0, 0);
  ASSERT_GT(actor1, 0);
  const fs::path run = dir / "fo";
  const auto episodes_logged = [&] {
    return fs::exists(run / "episodes.csv") ? CountLines(run / "episodes.csv") - 1 : 0;
  };
  // Mid-run, once actor 1 has finished some episodes of its own, it dies without any chance to
  // clean up.
  auto deadline = std::chrono::steady_clock::now() + 90s;
  while (EpisodesOf(run / "episodes.csv", 1) < 10 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_GE(EpisodesOf(run / "episodes.csv", 1), 10) << ReadFile(dir / "learner.log");
  ASSERT_LT(episodes_logged(), 100) << "the run is too far on to test a kill mid-run";
  ASSERT_EQ(kill(actor1, SIGKILL), 0);
  int st = 0;
  waitpid(actor1, &st, 0);
  const int at_kill = episodes_logged();
  const pid_t actor2 = Start(with({"actor", "--actor-id", "2"}), dir / "actor2.log");
  ASSERT_GT(actor2, 0);

  EXPECT_EQ(WaitExit(learner, 120s), 0) << ReadFile(dir / "learner.log");
  EXPECT_EQ(WaitExit(actor0, 20s), 0) << ReadFile(dir / "actor0.log");
  EXPECT_EQ(WaitExit(actor2, 20s), 0) << ReadFile(dir / "actor2.log");
  EXPECT_EQ(WaitExit(replay, 20s), 0) << ReadFile(dir / "replay.log");
  EXPECT_GT(episodes_logged(), at_kill);
  EXPECT_GE(episodes_logged(), 150);

  const auto ledger = ReadText<skysep::pb::ReplayLedger>(run / "replay_ledger.txtpb");
  const auto a0 = ReadText<skysep::pb::ActorLedger>(run / "actor-0_ledger.txtpb");
  const auto a2 = ReadText<skysep::pb::ActorLedger>(run / "actor-2_ledger.txtpb");
  EXPECT_FALSE(fs::exists(run / "actor-1_ledger.txtpb"));  // it never got to write one
  // The newcomer started with the learner's current policy, not the initial one.
  EXPECT_GT(a2.first_weights_version(), 0) << a2.DebugString();
  EXPECT_LT(a2.first_weights_after_s(), 10.0) << a2.DebugString();
  EXPECT_GT(a2.env_steps(), 0);
  // Survivors: every record sent is stored exactly once, with no sequence gap.
  for (const auto* a : {&a0, &a2}) {
    const std::string who = "actor-" + std::to_string(a->actor_id());
    const auto* got = Find(ledger, who);
    ASSERT_NE(got, nullptr) << who << "\n" << ledger.DebugString();
    EXPECT_GT(a->records(), 0);
    EXPECT_EQ(got->records(), a->records()) << who;
    EXPECT_EQ(got->messages(), a->messages()) << who;
    EXPECT_EQ(got->gaps(), 0) << who;
    EXPECT_EQ(got->duplicates(), 0) << who;
    EXPECT_EQ(got->rejected_records(), 0) << who;
  }
  // The killed actor: what arrived arrived once.
  const auto* dead = Find(ledger, "actor-1");
  ASSERT_NE(dead, nullptr) << ledger.DebugString();
  EXPECT_GT(dead->records(), 0);
  EXPECT_EQ(dead->duplicates(), 0);
  EXPECT_EQ(ledger.dropped_messages(), 0);
  if (!::testing::Test::HasFailure() && !std::getenv("SKYSEP_KEEP_TEST_DIR")) fs::remove_all(dir);
}

}  // namespace
