// The supervisor's process table over stand-in processes (sh scripts): who is started, who is
// replaced, how the run ends and with which exit code.
#include "runtime/supervisor.h"

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "common/error.h"
#include "runtime/supervision.h"

namespace skysep::runtime {
namespace {

namespace fs = std::filesystem;

class SupervisorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("skysep_supervisor_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    plan_.run_id = "sv";
    plan_.run_dir = dir_.string();
    plan_.program = "/bin/sh";
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Each stand-in appends "<role> <index>" to `started` when it starts. The learner, stopped by
  // SIGTERM, leaves `stopped` (as the real one sends the run's stop) and exits 130; the replay
  // ends cleanly once it sees it.
  void Scripts(const std::string& learner_body, const std::string& actor_body) {
    const std::string d = dir_.string();
    plan_.args = [=](Role role, int index) -> std::vector<std::string> {
      const std::string log = "echo " + std::string(RoleName(role)) + " " + std::to_string(index) +
                              " >> " + d + "/started; ";
      switch (role) {
        case Role::kReplay:
          return {"-c", log + "while [ ! -f " + d + "/stopped ]; do sleep 0.02; done; exit 0"};
        case Role::kLearner:
          return {"-c", log + "trap 'touch " + d + "/stopped; exit 130' TERM; " + learner_body};
        default:
          return {"-c", log + actor_body};
      }
    };
  }
  std::string Started() const {
    std::ifstream f(dir_ / "started");
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
  }

  fs::path dir_;
  LaunchPlan plan_;
};

// A learner that finishes ends the run with its exit code; the actors and the replay that
// follow its stop are not failures.
TEST_F(SupervisorTest, ALearnerThatFinishesEndsTheRunWithExitZero) {
  plan_.actors = 2;
  Scripts("sleep 0.3; touch " + dir_.string() + "/stopped; exit 0",
          "while [ ! -f " + dir_.string() + "/stopped ]; do sleep 0.02; done; exit 0");
  EXPECT_EQ(Supervise(plan_), kExitOk);
  const std::string s = Started();
  for (const char* p : {"replay 0\n", "learner 0\n", "actor 0\n", "actor 1\n"}) {
    EXPECT_NE(s.find(p), std::string::npos) << s;
  }
  EXPECT_EQ(s.find("actor 2"), std::string::npos) << s;
}

// An actor that dies is replaced by one with the next free id, up to the limit; the next death
// stops the learner (SIGTERM) and fails the run.
TEST_F(SupervisorTest, DeadActorsAreReplacedUpToTheLimitThenTheRunFails) {
  plan_.actors = 1;
  plan_.max_actor_restarts = 3;
  Scripts("while :; do sleep 0.02; done", "exit 1");
  EXPECT_EQ(Supervise(plan_), kExitFailed);
  const std::string s = Started();
  for (const char* p : {"actor 0\n", "actor 1\n", "actor 2\n", "actor 3\n"}) {
    EXPECT_NE(s.find(p), std::string::npos) << s;
  }
  EXPECT_EQ(s.find("actor 4"), std::string::npos) << s;
  EXPECT_TRUE(fs::exists(dir_ / "stopped"));  // the learner was told to stop
}

// Learner ranks 1.. are started as learners with their rank; a rank that dies stops the
// learner group.
TEST_F(SupervisorTest, ADeadLearnerRankStopsTheRun) {
  plan_.actors = 0;
  plan_.learners = 2;
  const std::string d = dir_.string();
  plan_.args = [=](Role role, int index) -> std::vector<std::string> {
    const std::string log = "echo " + std::string(RoleName(role)) + " " + std::to_string(index) +
                            " >> " + d + "/started; ";
    if (role == Role::kReplay) {
      return {"-c", log + "while [ ! -f " + d + "/stopped ]; do sleep 0.02; done; exit 0"};
    }
    if (index == 1) return {"-c", log + "exit 3"};
    return {"-c",
            log + "trap 'touch " + d + "/stopped; exit 130' TERM; while :; do sleep 0.02; done"};
  };
  EXPECT_EQ(Supervise(plan_), kExitFailed);
  const std::string s = Started();
  EXPECT_NE(s.find("learner 1\n"), std::string::npos) << s;
  EXPECT_TRUE(fs::exists(dir_ / "stopped"));
}

// A learner that fails (exit 1, no stop sent) fails the run; the replay is signalled at once.
TEST_F(SupervisorTest, ALearnerThatFailsFailsTheRun) {
  plan_.actors = 1;
  Scripts("sleep 0.2; exit 1", "trap 'exit 0' TERM; while :; do sleep 0.02; done");
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(Supervise(plan_), kExitFailed);
  // No grace period for a learner that sent no stop (the replay's script ends on `stopped`
  // only, so it is ended by SIGTERM: its status counts as the learner's failure, named first).
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(8));
}

TEST(SupervisorPlanTest, APlanWithoutArgumentsIsRefused) {
  LaunchPlan plan;
  EXPECT_THROW(Supervise(plan), Error);
}

}  // namespace
}  // namespace skysep::runtime
