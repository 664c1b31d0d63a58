#include "runtime/supervisor.h"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <optional>
#include <thread>

#include <fmt/format.h>

#include "common/error.h"
#include "common/log.h"
#include "common/stop.h"
#include "runtime/supervision.h"

namespace skysep::runtime {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// Starts `program args...` as a child process. The argument vector is built before fork: the
// child makes system calls only (a forked child of a threaded process may not allocate).
pid_t Spawn(const std::string& program, const std::vector<std::string>& args) {
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(program.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw Error(ErrorCode::kUnavailable, "cannot start a process: fork failed");
  if (pid == 0) {
    // Its own process group: a Ctrl-C at the terminal reaches the supervisor only, which passes
    // it on (one signal each). Stop (SIGHUP) when the supervisor dies, instead of waiting for
    // it forever.
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGHUP);
    if (getppid() != parent) _exit(1);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

struct Child {
  std::string name;
  ProcessKind kind;
  pid_t pid;
  bool running = true;
  int status = 0;  // waitpid's, once it has ended
};

class Supervisor {
 public:
  explicit Supervisor(const LaunchPlan& plan)
      : plan_(plan), policy_(plan.max_actor_restarts), next_actor_id_(plan.actors) {}

  int Run() {
    // The children run in their own process groups: signals reach this process, which passes
    // them on (ForwardSignals). Children stopping for it are not failures.
    stop::InstallHandlers(/*supervise=*/true);
    forwarded_ = stop::Signals();
    Start();
    WatchUntilTheLearnerEnds();
    // A learner that failed (not 0, not 130) may have sent no stop: signal at once.
    const std::chrono::seconds grace = SupervisionPolicy::LearnerSentStop(status_) ? 10s : 0s;
    learner_running_ = false;
    StopChildren(/*actors_now=*/true, grace, 5s);
    StopChildren(/*actors_now=*/false, grace, 120s);
    return Finish();
  }

 private:
  void Start() {
    others_.push_back(
        {"replay", ProcessKind::kReplay, Spawn(plan_.program, plan_.args(Role::kReplay, 0))});
    // Learner rank 0 is "the learner"; ranks 1.. are supervised with the others (their failure
    // ends the run: rank 0 checkpoints and exits when the group breaks).
    learner_pid_ = Spawn(plan_.program, plan_.args(Role::kLearner, 0));
    learner_running_ = true;
    for (int r = 1; r < plan_.learners; ++r) {
      others_.push_back({"learner rank " + std::to_string(r), ProcessKind::kLearnerRank,
                         Spawn(plan_.program, plan_.args(Role::kLearner, r))});
    }
    for (int i = 0; i < plan_.actors; ++i) StartActor(i);
    logger_->info("started replay, {} and {} actor(s) on DDS domain {} (run '{}')",
                  plan_.learners > 1 ? fmt::format("{} learner ranks", plan_.learners) : "learner",
                  plan_.actors, plan_.domain_id, plan_.run_id);
  }

  void StartActor(int id) {
    others_.push_back({SenderName(Role::kActor, id), ProcessKind::kActor,
                       Spawn(plan_.program, plan_.args(Role::kActor, id))});
  }

  // Until the learner ends: an actor that dies is replaced by a new one (new id, so ledgers stay
  // apart), up to max_actor_restarts times; a dead replay or learner rank, or too many actor
  // deaths, stops the learner (it checkpoints on SIGTERM), which would otherwise wait forever.
  void WatchUntilTheLearnerEnds() {
    std::optional<Clock::time_point> others_gone_at;
    while (waitpid(learner_pid_, &status_, WNOHANG) == 0) {
      ForwardSignals();
      for (size_t k = 0; k < others_.size(); ++k) {
        int st = 0;
        if (!others_[k].running || waitpid(others_[k].pid, &st, WNOHANG) != others_[k].pid) {
          continue;
        }
        others_[k].running = false;
        others_[k].status = st;
        OnEnded(others_[k]);  // may add a child: others_[k] is not used after it
      }
      // Everyone else has stopped, so the learner has nothing left to do but exit.
      if (std::none_of(others_.begin(), others_.end(), [](const Child& c) { return c.running; })) {
        if (!others_gone_at) others_gone_at = Clock::now();
        if (Clock::now() - *others_gone_at > 60s) {
          logger_->error("the learner did not exit within 60 s of the other processes; killed");
          kill(learner_pid_, SIGKILL);
          waitpid(learner_pid_, &status_, 0);
          learner_hung_ = true;
          return;
        }
      }
      std::this_thread::sleep_for(50ms);
    }
  }

  void OnEnded(Child c) {
    const SupervisionPolicy::Action act =
        policy_.OnEnded(c.kind, c.name, c.status, stop::Requested());
    if (act == SupervisionPolicy::Action::kReplaceActor) {
      const int id = next_actor_id_++;
      logger_->warn(
          "{} exited before the run ended ({}); starting {} in its place (restart {} "
          "of {})",
          c.name, DescribeExit(c.status), SenderName(Role::kActor, id), policy_.restarts(),
          policy_.max_restarts());
      StartActor(id);
    } else if (act == SupervisionPolicy::Action::kStopLearner) {
      // A learner rank: rank 0 notices at its next collective, checkpoints and exits.
      logger_->error("run '{}': {}; {}", plan_.run_id, policy_.failure(),
                     c.kind == ProcessKind::kLearnerRank
                         ? "the learner group stops (rank 0 writes a checkpoint)"
                         : "stopping the learner (it writes a checkpoint)");
      kill(learner_pid_, SIGTERM);
    }
  }

  // The first stop goes to the learner and the actors (the learner checkpoints and tells the
  // replay to stop, so the replay saves its table undisturbed); each further one to every child.
  void ForwardSignals() {
    for (; forwarded_ < stop::Signals(); ++forwarded_) {
      const bool first = forwarded_ == 0;
      logger_->warn("stop requested: passing it on to the {}",
                    first ? "learner and the actors" : "processes (they exit now)");
      if (learner_running_) kill(learner_pid_, SIGTERM);
      for (const Child& c : others_) {
        if (c.running && (!first || c.kind != ProcessKind::kReplay)) kill(c.pid, SIGTERM);
      }
    }
  }

  // After the learner's end the others end by themselves. The actors (`actors_now`) or else the
  // replay still running after `grace` get SIGTERM, and SIGKILL `kill_after` later. The replay
  // is signalled only when no actor is left (it takes the records in flight, then saves its
  // table: 18 s for a full one).
  void StopChildren(bool actors_now, std::chrono::seconds grace, std::chrono::seconds kill_after) {
    const auto term_at = Clock::now() + grace, kill_at = term_at + kill_after;
    bool termed = false;
    while (true) {
      ForwardSignals();
      bool left = false;
      for (Child& c : others_) {
        if (!c.running || (c.kind == ProcessKind::kReplay) == actors_now) continue;
        int st = 0;
        if (waitpid(c.pid, &st, WNOHANG) == c.pid) {
          c.running = false;
          c.status = st;
        } else if (Clock::now() > kill_at) {
          logger_->warn("{} did not stop after SIGTERM; killed", c.name);
          kill(c.pid, SIGKILL);
          waitpid(c.pid, &st, 0);
          c.running = false;
          c.status = st;
        } else {
          left = true;
          if (!termed && Clock::now() > term_at) kill(c.pid, SIGTERM);
        }
      }
      if (!left) return;
      if (Clock::now() > term_at) termed = true;
      std::this_thread::sleep_for(50ms);
    }
  }

  int Finish() const {
    std::optional<int> replay_status;
    for (const Child& c : others_) {
      if (c.kind == ProcessKind::kReplay) replay_status = c.status;
    }
    const auto result = policy_.Finish(status_, learner_hung_, replay_status, plan_.run_dir);
    if (!result.error.empty()) {
      logger_->error("run '{}' failed: {}; outputs in {}", plan_.run_id, result.error,
                     plan_.run_dir);
    } else {
      logger_->info("run '{}' finished (learner exit status {}); outputs in {}", plan_.run_id,
                    result.exit_code, plan_.run_dir);
    }
    return result.exit_code;
  }

  const LaunchPlan& plan_;
  std::shared_ptr<spdlog::logger> logger_ = log::Get("train");
  SupervisionPolicy policy_;
  std::vector<Child> others_;
  pid_t learner_pid_ = -1;
  bool learner_running_ = false;
  bool learner_hung_ = false;
  int status_ = 0;  // the learner's, from waitpid
  int next_actor_id_;
  int forwarded_ = 0;
};

}  // namespace

int Supervise(const LaunchPlan& plan) {
  if (!plan.args) throw Error(ErrorCode::kInvalidArgument, "LaunchPlan.args is not set");
  return Supervisor(plan).Run();
}

}  // namespace skysep::runtime
