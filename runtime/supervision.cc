#include "runtime/supervision.h"

#include <sys/wait.h>

#include <csignal>
#include <cstring>

#include <fmt/format.h>

namespace skysep::runtime {

std::string DescribeExit(int wait_status) {
  if (WIFSIGNALED(wait_status)) {
    const int sig = WTERMSIG(wait_status);
    return fmt::format("signal {} ({})", sig, strsignal(sig));
  }
  return fmt::format("exit status {}", WIFEXITED(wait_status) ? WEXITSTATUS(wait_status) : -1);
}

SupervisionPolicy::Action SupervisionPolicy::OnEnded(ProcessKind kind, const std::string& name,
                                                     int wait_status, bool stopping) {
  const bool clean = WIFEXITED(wait_status) && WEXITSTATUS(wait_status) == kExitOk;
  if (stopping || !failure_.empty() || clean) return Action::kNone;
  if (kind == ProcessKind::kActor && restarts_ < max_restarts_) {
    ++restarts_;
    return Action::kReplaceActor;
  }
  failure_ = fmt::format(
      "{} exited before the run ended ({}){}", name, DescribeExit(wait_status),
      kind == ProcessKind::kActor ? fmt::format(" after {} actor restarts", restarts_) : "");
  return Action::kStopLearner;
}

bool SupervisionPolicy::LearnerSentStop(int wait_status) {
  return WIFEXITED(wait_status) &&
         (WEXITSTATUS(wait_status) == kExitOk || WEXITSTATUS(wait_status) == kExitInterrupted);
}

SupervisionPolicy::Result SupervisionPolicy::Finish(int learner_status, bool learner_hung,
                                                    std::optional<int> replay_status,
                                                    const std::string& run_dir) const {
  std::string failure = failure_;
  // A learner that ended with an error (neither done nor stopped) failed the run itself; the
  // others' ends follow from it (a domain it could not join fails every process alike).
  if (failure.empty() && !learner_hung && WIFEXITED(learner_status) &&
      !LearnerSentStop(learner_status)) {
    failure = fmt::format("the learner exited before the run ended ({}; see its log above)",
                          DescribeExit(learner_status));
  }
  // The replay's last act is saving its table: a failed or cut-short save is a failed run (a
  // resume would restore an older table), whatever the learner did.
  if (failure.empty() && replay_status &&
      !(WIFEXITED(*replay_status) && WEXITSTATUS(*replay_status) == kExitOk)) {
    failure = fmt::format(
        "the replay service ended with {} after the run, so its table in {} is "
        "not this run's latest (see its log above)",
        DescribeExit(*replay_status), run_dir);
  }
  if (learner_hung) return {kExitFailed, "the learner hung after the run"};
  if (!failure.empty()) return {kExitFailed, failure};
  if (WIFSIGNALED(learner_status)) {
    const int sig = WTERMSIG(learner_status);
    return {kExitFailed,
            fmt::format(
                "the learner was killed by {}{}", DescribeExit(learner_status),
                sig == SIGKILL ? ", e.g. by the kernel's out-of-memory killer (see dmesg)" : "")};
  }
  return {WIFEXITED(learner_status) ? WEXITSTATUS(learner_status) : kExitFailed, ""};
}

}  // namespace skysep::runtime
