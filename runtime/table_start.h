// How a run's replay table starts, one policy for the replay process and the in-process
// trainer: the remains of a save cut short are removed; a resume restores the run's table,
// refuses one older than the learner's checkpoint unless accepted (replay::PrepareTable), and,
// without a table, refills it: a "refill" row in the run's events.csv at the checkpoint's
// episode, the learner waiting for replay.min_size_transitions.
#pragma once

#include <cstdint>

#include "runtime/run_plan.h"

namespace skysep::replay {
class ReplayService;
}

namespace skysep::runtime {

struct TableStart {
  int64_t restored = 0;             // transitions restored from the run's table
  bool refills = false;             // resumed from a checkpoint without a table
  int64_t checkpoint_episodes = 0;  // the checkpoint's episode count, when it refills
};

// Decides and restores; writes nothing of the run. Throws as replay::PrepareTable.
TableStart StartTable(replay::ReplayService* service, const RunPaths& paths, bool resume,
                      bool accept_older);
// Writes what the start means for the run's record: the "refill" event when it refills.
// Throws Error(kIo).
void RecordTableStart(const TableStart& start, const RunPaths& paths, int64_t min_size_transitions);

}  // namespace skysep::runtime
