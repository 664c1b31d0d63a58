// Who waits on whom in a run, from what its processes report: the verdict the monitor, its
// dashboard and the learner's progress line show (docs/monitoring.md says how to read it).
#pragma once

#include <cstdint>
#include <string>

namespace skysep {

struct BottleneckInputs {
  bool has_learner = false, has_replay = false;
  double learner_wait_fraction = 0;  // of wall time, waiting for batches
  double actors_held_fraction = 0;   // mean over actors: held back by the replay's permit
  int64_t replay_transitions = 0;
  int64_t replay_min_transitions = 0;  // 0 when unknown
  int actors = 0;
};
struct Verdict {
  std::string kind;  // "learner-bound", "actor-bound", "balanced", "filling", "unknown"
  std::string why;   // the figures behind it, in words
};
// Learner-bound: actors are held back (> 20 % of their time) while the learner rarely waits
// (< 10 %); actor-bound: the learner waits (> 20 %) while actors are rarely held (< 10 %);
// "filling" while the learner waits for a replay still below its start size; else balanced.
Verdict JudgeBottleneck(const BottleneckInputs& in);

}  // namespace skysep
