// What the supervisor of an all-in-one run (`skysep train --transport dds`, supervisor.h)
// decides when one of its processes ends, apart from the processes themselves: the exit-code
// protocol every skysep process follows, and the policy over the table of processes (a dead
// actor is replaced, a dead replay or learner rank stops the run, the run's result).
#pragma once

#include <optional>
#include <string>

namespace skysep::runtime {

// The exit codes of a run's processes.
inline constexpr int kExitOk = 0;             // the run ended (done, or the learner's stop)
inline constexpr int kExitFailed = 1;         // an error, logged by the process
inline constexpr int kExitInterrupted = 130;  // stopped early on a signal, cleanly (the
                                              // learner: with a checkpoint and the run's stop)

// The processes the supervisor watches (learner rank 0, "the learner", is watched apart).
enum class ProcessKind { kReplay, kLearnerRank, kActor };

// "exit status N" or "signal N (name)", for a waitpid status.
std::string DescribeExit(int wait_status);

class SupervisionPolicy {
 public:
  explicit SupervisionPolicy(int max_actor_restarts = 3) : max_restarts_(max_actor_restarts) {}

  enum class Action {
    kNone,          // an end that follows a stop: nothing to do
    kReplaceActor,  // start a new actor with the next free id
    kStopLearner,   // the run failed (failure()): SIGTERM to the learner, which checkpoints
  };
  // Process `name` of `kind` ended with `wait_status` while the learner runs. `stopping`: a stop
  // was requested (a signal). Exit 0 only follows a stop; anything else is a death.
  Action OnEnded(ProcessKind kind, const std::string& name, int wait_status, bool stopping);
  // Why the run failed ("" while it has not), and the actor restarts so far.
  const std::string& failure() const { return failure_; }
  int restarts() const { return restarts_; }
  int max_restarts() const { return max_restarts_; }

  // Whether a learner that ended with `wait_status` sent the run's stop (it exited 0 or 130):
  // the others then get a grace period to end by themselves.
  static bool LearnerSentStop(int wait_status);

  // The run's end, once every process has: the learner's status (or that it hung and was
  // killed), and the replay's (its last act is saving the table). `error` is empty when the
  // run succeeded; `exit_code` is what `train` exits with.
  struct Result {
    int exit_code;
    std::string error;
  };
  Result Finish(int learner_status, bool learner_hung, std::optional<int> replay_status,
                const std::string& run_dir) const;

 private:
  int max_restarts_;
  int restarts_ = 0;
  std::string failure_;
};

}  // namespace skysep::runtime
