#include "runtime/table_start.h"

#include <filesystem>

#include <fmt/format.h>

#include "learner/checkpoint_meta.h"
#include "learner/episode_log.h"
#include "replay/replay_server.h"

namespace skysep::runtime {

TableStart StartTable(replay::ReplayService* service, const RunPaths& paths, bool resume,
                      bool accept_older) {
  TableStart s;
  s.restored = replay::PrepareTable(service, paths.table, paths.checkpoint, resume, accept_older);
  if (resume && s.restored == 0 && std::filesystem::exists(paths.checkpoint)) {
    s.refills = true;
    s.checkpoint_episodes = learner::ReadCheckpointMeta(paths.checkpoint).counters.episodes;
  }
  return s;
}

void RecordTableStart(const TableStart& start, const RunPaths& paths,
                      int64_t min_size_transitions) {
  if (!start.refills) return;
  learner::AppendRunEvent(paths.dir, {start.checkpoint_episodes, "refill",
                                      fmt::format("no replay table restored: the learner waits "
                                                  "for {} transitions",
                                                  min_size_transitions)});
}

}  // namespace skysep::runtime
