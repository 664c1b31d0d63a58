// `train --transport dds` and `experiment` over DDS: the supervisor that starts replay, learner
// and actors as child processes on this machine, replaces actors that die, passes a stop on,
// and waits for the run to end.
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <optional>
#include <thread>

#include <fmt/format.h>

#include "cli/commands.h"
#include "common/config.h"
#include "common/error.h"
#include "common/log.h"
#include "common/run_lock.h"
#include "common/stop.h"
#include "runtime/graph.h"
#include "runtime/supervision.h"

namespace skysep::cli {
namespace {

using runtime::DescribeExit;
using runtime::ProcessKind;
using runtime::SupervisionPolicy;

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// Starts `skysep <args>` as a child process. The argument vector is built before fork: the
// child makes system calls only (a forked child of a threaded process may not allocate).
pid_t Spawn(const std::vector<std::string>& args) {
  static char self[] = "/proc/self/exe";
  std::vector<char*> argv;
  argv.push_back(self);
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
    execv(self, argv.data());
    _exit(127);
  }
  return pid;
}

}  // namespace

int TrainOverDds(const pb::Config& config, const CommonOptions& common, int actors, bool resume,
                 bool accept_older_table) {
  NameProcess("train");
  auto logger = log::Get("train");
  const std::string run_dir = config.run().out_dir() + "/" + config.run().run_id();
  std::filesystem::create_directories(run_dir);
  // Refused before anything is written when another trainer holds the run (its learner keeps
  // the lock; this one's learner takes it once started).
  { RunLock probe(run_dir); }
  const std::string cfg = run_dir + "/config.txtpb";
  SaveConfig(config, cfg);
  const std::vector<std::string> base = {"--config", cfg, "--log-level", common.log_level};
  const auto args = [&](std::vector<std::string> a, bool with_resume) {
    a.insert(a.end(), base.begin(), base.end());
    if (with_resume) a.push_back("--resume");
    return a;
  };
  const auto actor_args = [&](int id) {
    return args({"actor", "--actor-id", std::to_string(id)}, false);
  };
  struct Child {
    std::string name;
    ProcessKind kind;
    pid_t pid;
    bool running = true;
    int status = 0;  // waitpid's, once it has ended
  };
  // The children run in their own process groups: a SIGINT or SIGTERM to this process (or a
  // Ctrl-C) is passed on as SIGTERM, the first to the learner and the actors (the learner
  // checkpoints and tells the replay to stop, so the replay saves its table undisturbed), each
  // further one to every child (they exit at once). Children stopping for it are not failures.
  stop::InstallHandlers(/*supervise=*/true);
  int forwarded = stop::Signals();
  std::vector<Child> others;
  std::vector<std::string> replay_args = {"replay"};
  if (resume && accept_older_table) replay_args.push_back("--accept-older-table");
  others.push_back({"replay", ProcessKind::kReplay, Spawn(args(replay_args, resume))});
  // Learner rank 0 is "the learner"; ranks 1.. are supervised with the others (their failure
  // ends the run: rank 0 checkpoints and exits when the group breaks).
  const int learners = config.learner().num_learners();
  const auto learner_args = [&](int rank) {
    std::vector<std::string> a = {"learner"};
    if (learners > 1) a.insert(a.end(), {"--rank", std::to_string(rank)});
    return args(a, resume);
  };
  const pid_t learner_pid = Spawn(learner_args(0));
  bool learner_running = true;
  for (int r = 1; r < learners; ++r) {
    others.push_back(
        {"learner rank " + std::to_string(r), ProcessKind::kLearnerRank, Spawn(learner_args(r))});
  }
  for (int i = 0; i < actors; ++i) {
    others.push_back(
        {runtime::SenderName(runtime::Role::kActor, i), ProcessKind::kActor, Spawn(actor_args(i))});
  }
  logger->info("started replay, {} and {} actor(s) on DDS domain {} (run '{}')",
               learners > 1 ? fmt::format("{} learner ranks", learners) : "learner", actors,
               config.transport().domain_id(), config.run().run_id());

  // Until the learner ends: an actor that dies is replaced by a new one (new id, so ledgers stay
  // apart), up to 3 times; a dead replay, or too many actor deaths, stops the run (the learner
  // checkpoints on SIGTERM), since the learner would otherwise wait forever.
  SupervisionPolicy policy(/*max_actor_restarts=*/3);
  int next_actor_id = actors;
  int status = 0;
  bool learner_hung = false;
  std::optional<Clock::time_point> others_gone_at;
  const auto running = [&](const Child& c) { return c.running; };
  const auto forward_signals = [&] {
    for (; forwarded < stop::Signals(); ++forwarded) {
      const bool first = forwarded == 0;
      logger->warn("stop requested: passing it on to the {}",
                   first ? "learner and the actors" : "processes (they exit now)");
      if (learner_running) kill(learner_pid, SIGTERM);
      for (const Child& c : others) {
        if (c.running && (!first || c.kind != ProcessKind::kReplay)) kill(c.pid, SIGTERM);
      }
    }
  };
  while (waitpid(learner_pid, &status, WNOHANG) == 0) {
    forward_signals();
    for (size_t k = 0; k < others.size(); ++k) {
      Child& c = others[k];
      int st = 0;
      if (!c.running || waitpid(c.pid, &st, WNOHANG) != c.pid) continue;
      c.running = false;
      c.status = st;
      const SupervisionPolicy::Action act = policy.OnEnded(c.kind, c.name, st, stop::Requested());
      if (act == SupervisionPolicy::Action::kReplaceActor) {
        const std::string name = runtime::SenderName(runtime::Role::kActor, next_actor_id);
        logger->warn(
            "{} exited before the run ended ({}); starting {} in its place (restart {} "
            "of {})",
            c.name, DescribeExit(st), name, policy.restarts(), policy.max_restarts());
        others.push_back({name, ProcessKind::kActor, Spawn(actor_args(next_actor_id++))});
      } else if (act == SupervisionPolicy::Action::kStopLearner) {
        // A learner rank: rank 0 notices at its next collective, checkpoints and exits.
        logger->error("run '{}': {}; {}", config.run().run_id(), policy.failure(),
                      c.kind == ProcessKind::kLearnerRank
                          ? "the learner group stops (rank 0 writes a checkpoint)"
                          : "stopping the learner (it writes a checkpoint)");
        kill(learner_pid, SIGTERM);
      }
    }
    // Everyone else has stopped, so the learner has nothing left to do but exit.
    if (std::none_of(others.begin(), others.end(), running)) {
      if (!others_gone_at) others_gone_at = Clock::now();
      if (Clock::now() - *others_gone_at > 60s) {
        logger->error("the learner did not exit within 60 s of the other processes; killed");
        kill(learner_pid, SIGKILL);
        waitpid(learner_pid, &status, 0);
        learner_hung = true;
        break;
      }
    }
    std::this_thread::sleep_for(50ms);
  }
  // After the learner's stop the others end by themselves. Actors still running after
  // 10 s get SIGTERM, and SIGKILL 5 s later. The replay is signalled only when no actor is left
  // (it takes the records in flight, then saves its table: 18 s for a full one) and is killed
  // only 120 s after that.
  const auto stop_children = [&](bool actors_now, std::chrono::seconds grace,
                                 std::chrono::seconds kill_after) {
    const auto term_at = Clock::now() + grace, kill_at = term_at + kill_after;
    bool termed = false;
    learner_running = false;
    while (true) {
      forward_signals();
      bool left = false;
      for (Child& c : others) {
        if (!c.running || (c.kind == ProcessKind::kReplay) == actors_now) continue;
        int st = 0;
        if (waitpid(c.pid, &st, WNOHANG) == c.pid) {
          c.running = false;
          c.status = st;
        } else if (Clock::now() > kill_at) {
          logger->warn("{} did not stop after SIGTERM; killed", c.name);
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
  };
  // A learner that failed (not 0, not 130) may have sent no stop: signal at once.
  const bool stop_sent = SupervisionPolicy::LearnerSentStop(status);
  const std::chrono::seconds grace = stop_sent ? 10s : 0s;
  stop_children(/*actors_now=*/true, grace, 5s);
  stop_children(/*actors_now=*/false, grace, 120s);
  std::optional<int> replay_status;
  for (const Child& c : others) {
    if (c.kind == ProcessKind::kReplay) replay_status = c.status;
  }
  const auto result = policy.Finish(status, learner_hung, replay_status, run_dir);
  if (!result.error.empty()) {
    logger->error("run '{}' failed: {}; outputs in {}", config.run().run_id(), result.error,
                  run_dir);
  } else {
    logger->info("run '{}' finished (learner exit status {}); outputs in {}", config.run().run_id(),
                 result.exit_code, run_dir);
  }
  return result.exit_code;
}

}  // namespace skysep::cli
