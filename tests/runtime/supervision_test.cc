// The supervisor's policy over a fake process table: wait statuses in, decisions out.
#include "runtime/supervision.h"

#include <sys/wait.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "runtime/processes.h"

namespace skysep::runtime {
namespace {

using Action = SupervisionPolicy::Action;

constexpr int Exited(int code) { return W_EXITCODE(code, 0); }
constexpr int Killed(int sig) { return W_EXITCODE(0, sig); }

TEST(SupervisionTest, ADeadActorIsReplacedUpToTheLimitThenTheRunStops) {
  SupervisionPolicy p(/*max_actor_restarts=*/3);
  EXPECT_EQ(p.OnEnded(ProcessKind::kActor, "actor-0", Killed(SIGKILL), false),
            Action::kReplaceActor);
  EXPECT_EQ(p.OnEnded(ProcessKind::kActor, "actor-2", Exited(1), false), Action::kReplaceActor);
  EXPECT_EQ(p.OnEnded(ProcessKind::kActor, "actor-3", Killed(SIGSEGV), false),
            Action::kReplaceActor);
  EXPECT_EQ(p.restarts(), 3);
  EXPECT_TRUE(p.failure().empty());
  EXPECT_EQ(p.OnEnded(ProcessKind::kActor, "actor-4", Killed(SIGKILL), false),
            Action::kStopLearner);
  EXPECT_EQ(p.failure(),
            "actor-4 exited before the run ended (signal 9 (Killed)) after 3 actor restarts");
  EXPECT_EQ(p.OnEnded(ProcessKind::kActor, "actor-1", Killed(SIGKILL), false), Action::kNone)
      << "the run has failed already: nothing more to start";
}

TEST(SupervisionTest, ADeadReplayOrLearnerRankStopsTheRun) {
  SupervisionPolicy replay;
  EXPECT_EQ(replay.OnEnded(ProcessKind::kReplay, "replay", Exited(1), false), Action::kStopLearner);
  EXPECT_EQ(replay.failure(), "replay exited before the run ended (exit status 1)");
  SupervisionPolicy rank;
  EXPECT_EQ(rank.OnEnded(ProcessKind::kLearnerRank, "learner rank 1", Killed(SIGKILL), false),
            Action::kStopLearner);
  EXPECT_EQ(rank.restarts(), 0) << "only actors are replaced";
}

TEST(SupervisionTest, AnEndAfterAStopOrAClean0IsNoDeath) {
  SupervisionPolicy p;
  EXPECT_EQ(p.OnEnded(ProcessKind::kActor, "actor-0", Killed(SIGTERM), /*stopping=*/true),
            Action::kNone);
  EXPECT_EQ(p.OnEnded(ProcessKind::kReplay, "replay", Exited(kExitOk), false), Action::kNone);
  EXPECT_EQ(p.restarts(), 0);
  EXPECT_TRUE(p.failure().empty());
}

TEST(SupervisionTest, TheLearnersExitCodeSaysWhetherItSentTheRunsStop) {
  EXPECT_TRUE(SupervisionPolicy::LearnerSentStop(Exited(kExitOk)));
  EXPECT_TRUE(SupervisionPolicy::LearnerSentStop(Exited(kExitInterrupted)));
  EXPECT_FALSE(SupervisionPolicy::LearnerSentStop(Exited(kExitFailed)));
  EXPECT_FALSE(SupervisionPolicy::LearnerSentStop(Killed(SIGKILL)));
}

TEST(SupervisionTest, TheRunsResultFromTheLearnerAndTheReplay) {
  const SupervisionPolicy ok;
  EXPECT_EQ(ok.Finish(Exited(0), false, Exited(0), "runs/r").exit_code, kExitOk);
  EXPECT_EQ(ok.Finish(Exited(0), false, Exited(0), "runs/r").error, "");
  const auto stopped = ok.Finish(Exited(kExitInterrupted), false, Exited(0), "runs/r");
  EXPECT_EQ(stopped.exit_code, kExitInterrupted) << "stopped early, cleanly: no failure";
  EXPECT_EQ(stopped.error, "");
  const auto learner_failed = ok.Finish(Exited(1), false, Exited(0), "runs/r");
  EXPECT_EQ(learner_failed.exit_code, kExitFailed);
  EXPECT_EQ(learner_failed.error,
            "the learner exited before the run ended (exit status 1; see its log above)");
  const auto unsaved = ok.Finish(Exited(0), false, Killed(SIGKILL), "runs/r");
  EXPECT_EQ(unsaved.exit_code, kExitFailed) << "the replay's table is not the run's latest";
  EXPECT_NE(unsaved.error.find("its table in runs/r is not this run's latest"), std::string::npos)
      << unsaved.error;
  const auto oom = ok.Finish(Killed(SIGKILL), false, Exited(0), "runs/r");
  EXPECT_EQ(oom.exit_code, kExitFailed);
  EXPECT_NE(oom.error.find("out-of-memory killer"), std::string::npos) << oom.error;
  EXPECT_EQ(ok.Finish(Killed(SIGKILL), /*learner_hung=*/true, Exited(0), "runs/r").error,
            "the learner hung after the run");
  SupervisionPolicy failed;
  failed.OnEnded(ProcessKind::kReplay, "replay", Killed(SIGKILL), false);
  const auto r = failed.Finish(Exited(kExitInterrupted), false, Killed(SIGKILL), "runs/r");
  EXPECT_EQ(r.exit_code, kExitFailed)
      << "a learner stopped by the supervisor does not make it a success";
  EXPECT_EQ(r.error, "replay exited before the run ended (signal 9 (Killed))");
}

}  // namespace
// A process whose teardown hangs (as Cyclone DDS 0.10.2's can) still ends, with its status, once
// the limit has passed; one whose teardown finishes ends at once with it.
TEST(SupervisionTest, AHungTeardownEndsWithTheStatusAfterTheLimit) {
  for (const bool hang : {true, false}) {
    const auto start = std::chrono::steady_clock::now();
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const int code = EndWithin(kExitInterrupted, std::chrono::seconds(1), "test");
      if (hang) std::this_thread::sleep_for(std::chrono::seconds(60));
      std::_Exit(code);
    }
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ASSERT_TRUE(WIFEXITED(status)) << hang;
    EXPECT_EQ(WEXITSTATUS(status), kExitInterrupted) << hang;
    if (hang) {
      EXPECT_GE(s, 0.9);
    }
    EXPECT_LT(s, 30) << "the 60 s hang was cut short";
  }
}

}  // namespace skysep::runtime
