// The supervisor of an all-in-one run on this machine (`skysep train --transport dds`,
// `experiment` over DDS): starts the replay, the learner ranks and the actors as child
// processes, replaces actors that die, passes a stop on, and waits for the run to end, deciding
// by the policy of supervision.h.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "runtime/graph.h"

namespace skysep::runtime {

struct LaunchPlan {
  std::string run_id;   // for the log
  std::string run_dir;  // named in the result's messages
  int domain_id = 0;    // for the log
  int learners = 1;     // learner ranks (rank 0 is "the learner")
  int actors = 1;       // actors started at first (ids 0 .. actors - 1)
  int max_actor_restarts = 3;
  // The program every process runs and its arguments for `role` (kReplay, kLearner, kActor) and
  // `index` (the learner's rank, the actor's id; replacements get the next free id).
  std::string program = "/proc/self/exe";
  std::function<std::vector<std::string>(Role role, int index)> args;
};

// Runs the plan to its end and returns the run's exit code (supervision.h): the learner's
// end ends the run, the actors are then given 10 s and the replay (which saves its table) 120 s
// before they are killed. A SIGINT or SIGTERM to this process is passed on as SIGTERM, the first
// to the learner and the actors, each further one to every child. Throws Error(kUnavailable)
// when a process cannot be started.
int Supervise(const LaunchPlan& plan);

}  // namespace skysep::runtime
